r"""One period of the protected control loop: observer → protection → controller → torque bounds.

Per sample k, with the encoder reading :math:`y_k` and the nominal reference
:math:`(q_d, \dot q_d, \ddot q_d)(t_k)`, :meth:`ControlCycle.step`

1. advances the sliding mode observer (eqs. 12–18) with :math:`y_k` and the torque
   :math:`u_{k-1}` it commanded one period before, giving :math:`\hat q, \dot{\hat q}, \hat\tau_d`;
2. updates the strong-disturbance flags (Fig. 5) and, when one is up, replaces the
   reference (Strategy 2, eqs. 37–39) or keeps it (Strategy 1), then blends back
   (:class:`nsmo.control.reaction.Protection`); or runs one of the reactions of :mod:`nsmo.control.safety`
   (stop categories, retract, float, admittance; not in the paper): stops 0 and 1 command the gravity torque
   and ask for the brakes (:attr:`ControlCycle.brake`), float commands the gravity torque alone;
3. computes the sliding mode torque (eqs. 24–30) on that reference;
4. bounds it (eqs. 35–36; centred on :math:`G(\hat q)` on arms that carry their weight);
5. saturates it at the drives' effort limits (the URDF's ``<limit effort>``, or ``torque_limit``),
   so the command never exceeds them, and, with ``torque_rate_limit``, limits its change per period; a saturated joint's period is not integrated into the
   controller's eq. (24) integral (anti-windup), and the saturated torque is what the observer
   is fed at the next step (not in the paper, whose drives are unlimited; docs/reproduction.md).

This is the object to run at 1 kHz: one call per sample, Pinocchio's ``Data`` reused,
every intermediate vector in preallocated buffers, and while no flag is up the
protection costs one compiled flag update. :func:`nsmo.sim.run_scenario` runs
exactly this cycle, and it gives the same torques as calling the three objects'
public methods in turn (``tests/control/test_cycle.py``).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._checks import as_vector, per_joint, positive_scalar
from .._numba import entry_point
from ..design import ControllerGains, ObserverGains
from ..errors import DesignError, InputError
from ..estimation import Estimate, SlidingModeObserver
from . import _kernels
from .controller import SlidingModeController
from ..detect import ProtectionParams
from ..detect.isolation import ContactIsolator, default_surface
from ..detect.provenance import check_record
from .reaction import Protection, ProtectionOutput

__all__ = ["ControlCycle"]

_ND = np.ndarray


#: The spacing of the surface the cycle isolates contacts on with ``phi_p = "isolated"``, m.
ONLINE_SPACING = 0.02

#: Largest |pole|·dt of the controller's A + K the cycle accepts (the rectangle rule of eq. 24's
#: integral and the zero-order hold of the torque need the poles well inside the sample rate).
CONTROLLER_RATE_LIMIT = 0.5


def _check_feedback(K: np.ndarray, dt: float, what: str, advice: str) -> None:
    """Refuse a feedback gain K whose fastest pole of A + K the period cannot carry (|p|·dt above
    :data:`CONTROLLER_RATE_LIMIT`)."""
    from ..design import state_space

    A, _, _ = state_space(K.shape[0] // 2)
    fastest = float(np.abs(np.linalg.eigvals(A + K)).max())
    if fastest * dt > CONTROLLER_RATE_LIMIT:
        raise DesignError(f"{what}, {fastest:.4g} rad/s, needs dt <= {CONTROLLER_RATE_LIMIT / fastest:.4g} s, "
                          f"not {dt:g} s: {advice}")


def _check_period(og: ObserverGains, cg: ControllerGains, dt: float) -> None:
    """Refuse gains the period cannot carry: e.g. gains designed for 1 ms run at 1 s command 10⁶ N m."""
    from ..design import RATE_LIMIT

    _check_feedback(cg.K, dt, "the controller's fastest pole", "design the gains for this period "
                                                                 "(design_controller(..., poles=...) slower)")
    if np.isfinite(og.bandwidth) and og.bandwidth * dt > RATE_LIMIT:
        raise DesignError(f"observer gains '{og.name}' (bandwidth {og.bandwidth:g} rad/s) need dt <= "
                          f"{RATE_LIMIT / og.bandwidth:.4g} s, not {dt:g} s: design them for this period "
                          "(design_observer(robot, dt))")


class ControlCycle:
    """The protected control loop of one robot: call :meth:`step` once per control period.

    Args:
        robot: The :class:`nsmo.Robot`.
        observer_gains: :class:`~nsmo.design.ObserverGains` (e.g. ``nsmo.design_observer(robot, dt)``).
        controller_gains: :class:`~nsmo.design.ControllerGains` (e.g. ``nsmo.design_controller(robot, og)``).
        protection: :class:`~nsmo.control.reaction.ProtectionParams`; ``None`` for the defaults
            with ``strategy=0`` (flags computed, no reaction).
        dt: Control period, s.
        torque_limit: Largest |torque| per joint (a number or n), default the URDF's effort limits
            (no limit where the URDF gives none).
        torque_rate_limit: Largest |du/dt| per joint, N m/s (a number or n; e.g. libfranka's 1000), default none.
            From the second command on (the first is the drive's starting point), every command, the reactions'
            steps to the gravity torque included, moves towards its target at most this fast; a joint it holds
            back is not integrated into eq. (24) (anti-windup, as for the effort limits).

    Raises:
        DesignError: Gains the period cannot carry (the controller's fastest pole times dt above
            0.5, or an observer bandwidth times dt above 1): gains carry what they were designed for.
        InputError: ``protection`` for another number of joints, or a bad ``torque_limit`` or ``torque_rate_limit``.

    Attributes (valid after a step; the arrays are overwritten by the next one, copy to keep):
        observer, controller, protection: The three parts, for their state and settings.
        u: The torque commanded at the last step (also the u_{k−1} of the next observer update; the array
            :meth:`step` returns, overwritten two steps later).
        u_ctrl: The controller's torque before the bounds.
        saturated: Whether a joint hit its torque limit (or its rate limit) at the last step.
        sensor_fault: Per joint, whether the encoder reading has been rejected by the observer's
            innovation gate for several samples in a row (a sensor fault, not a collision: the
            flags and the torque never see it); ``observer.rejected`` counts rejected readings.
        estimate: The observer's :class:`~nsmo.Estimate` (read-only views).
        reference: The :class:`~nsmo.control.reaction.ProtectionOutput` tracked at the last step.
        isolator: With ``phi_p = "isolated"``, the :class:`~nsmo.detect.isolation.ContactIsolator` that gives
            Strategy 2 the obstacle's side, and retract and admittance the contact's direction, while a flag is up
            (else ``None``).
    """

    def __init__(self, robot, observer_gains: ObserverGains, controller_gains: ControllerGains,
                 protection: ProtectionParams | None, dt: float, *, torque_limit=None, torque_rate_limit=None):
        dt = positive_scalar(dt, "dt")
        n = robot.n
        self.robot, self.n, self.dt = robot, n, dt
        self.observer = SlidingModeObserver(robot, observer_gains, dt)
        self.controller = SlidingModeController(robot, controller_gains, dt)
        params = ProtectionParams(n=n, strategy=0) if protection is None else protection
        if params.n != n:
            raise InputError("protection", f"ProtectionParams for {params.n} joints on the {n}-joint robot '{robot.name}'")
        _check_period(observer_gains, controller_gains, dt)
        if params.calibrated is not None:       # thresholds hold for the observer they were calibrated with
            check_record(params.calibrated, params.calibrated.get("source", "thresholds"), robot, dt=dt,
                         gains=observer_gains)
        self.protection = Protection(params, dt, tau_max=robot.tau_max, v_max=robot.v_max)
        # phi_p = "isolated": the obstacle's side from the contact isolated from τ̂_d, fitted only while a flag is up,
        # on a surface sampled 2 cm apart (a quarter of the points of 1 cm: the side is a sign, the direction a fit)
        self.isolator = (ContactIsolator(robot, params.tau_s, default_surface(robot, spacing=ONLINE_SPACING),
                                         contact=params.contact) if params.isolated else None)
        self._side = None
        if self.isolator is not None:
            est = self.observer.estimate
            self._side = lambda: self.isolator.side(est.q, est.tau_d)
            self.protection.contact_torque = lambda: self.isolator.explained(est.q, est.tau_d)
        # the command of this period and of the last one, two buffers in turn (no allocation per period)
        self._u_pair = np.zeros((2, n))
        self._ua, self._ub = self._u_pair[0], self._u_pair[1]
        self.u = self._ua
        self.u_ctrl = np.zeros(n)
        self.saturated = False
        lim = robot.tau_max if torque_limit is None else per_joint(torque_limit, n)
        if lim is None or np.isnan(lim).any() or np.any(lim <= 0):
            raise InputError("torque_limit", f"expected a positive limit or {n} of them (N m), got {torque_limit!r}")
        self._limit = np.array(lim, dtype=float)      # read by compiled code that does not check its type (_finish)
        rate = np.full(n, np.inf) if torque_rate_limit is None else per_joint(torque_rate_limit, n)
        if rate is None or np.isnan(rate).any() or np.any(rate <= 0):
            raise InputError("torque_rate_limit", f"expected a positive limit or {n} of them (N m/s), got "
                                                  f"{torque_rate_limit!r}")
        self.torque_rate_limit = np.array(rate, dtype=float)
        self._rate_dt = self.torque_rate_limit * dt
        self._rated = bool(np.isfinite(rate).any())
        if self._rated and self.protection.safety is not None:       # stops the rate-limited drives can follow
            model, data = robot.model, robot.model.createData()
            self.protection.safety.stop_jerk = lambda q: self.torque_rate_limit / np.diag(pin.crba(model, data, q))
            self.protection.safety.stiffness = np.abs(np.diag(controller_gains.K[n:, :n]))   # k_i = p₁p₂ (retract)
            self.protection.safety.damping = np.abs(np.diag(controller_gains.K[n:, n:]))     # c_i = p₁ + p₂
        self._reacting = params.reaction is not None      # a reaction of nsmo.control.safety (else none of its paths)
        self._hold_rows = self._hold_gains(params, dt)
        self._held = False
        self.estimate: Estimate = self.observer.estimate
        self.reference: ProtectionOutput | None = None
        self._gravity = (robot.model, robot.model.createData()) if robot.gravity_loaded else None
        self._zero = np.zeros(n)
        self._zero.flags.writeable = False
        self._from_prev = False                # the first command's change is limited from u (reset(u_prev))
        # The everyday period and a return's fused (step): one observer sub-step, Fig. 5's band alone.
        self._fusable = observer_gains.substeps == 1 and self.protection.flagger.band_only
        self._track_bounded = self.protection.bounding     # while tracking the bounds act always or never
        self._obs_buf, self._ctl_buf = self.observer.buffers, self.controller.buffer
        self._flagger = self.protection.flagger
        self._flag_buf = self._flagger.buffers
        self._qhat, self._vh, self._tau = (self.observer.position_estimate, self.observer.velocity_input,
                                           self.observer.torque_input)
        self._acc, self._u_law, self._reading = self.controller.acceleration, self.controller.torque, self.observer.reading
        model, data = self._pin = robot.model, robot.model.createData()
        # ... its two kernels on the cycle's own buffers and Pinocchio's results called without numba's dispatcher
        # (about 0.5 µs a period; the inputs a caller passes go through cycle_begin, which the dispatcher checks)
        q0 = pin.neutral(model)
        M0, g0 = pin.crba(model, data, q0), pin.aba(model, data, q0, np.zeros(n), np.zeros(n))
        V, X, _ = self._obs_buf
        self._quiet = entry_point(_kernels.cycle_quiet, g0, M0, V, X, *self._flag_buf, self._ctl_buf)
        r0 = pin.rnea(model, data, q0, np.zeros(n), np.zeros(n))
        self._finish = entry_point(_kernels.cycle_finish, r0, self._ctl_buf, V, self._limit, self._ua)
        self._law = entry_point(_kernels.cycle_law, r0, self._ctl_buf, V)
        self._ref_rows = self._ctl_buf[_kernels.C_REF:_kernels.C_REF + 3, :n]   # the fused period's reference

    def _hold_gains(self, params: ProtectionParams, dt: float):
        """stop2's hold: the controller's :meth:`~SlidingModeController.feedback_rows` for the task's K and for K
        placed at ``params.hold_poles``; None without hold poles."""
        if params.reaction != "stop2" or params.hold_poles is None:
            return None
        from ..design import place_controller

        K = place_controller(self.n, params.hold_poles)
        _check_feedback(K, dt, "protection.hold_poles: the fastest", "place them slower")
        ctl = self.controller
        return ctl.feedback_rows(ctl.gains.K), ctl.feedback_rows(K)

    def _hold_stiffness(self, mode: str) -> None:
        """The controller's gains for the protection's mode: the hold's while stop2 stops and holds (modes
        ``"react"`` and ``"hold"``), the task's otherwise."""
        held = mode == "react" or mode == "hold"
        if held != self._held:
            self.controller.use_feedback(self._hold_rows[held])
            self._held = held

    @property
    def torque_limit(self) -> np.ndarray:
        """The largest |torque| per joint, N m (a read-only view)."""
        v = self._limit.view()
        v.flags.writeable = False
        return v

    @property
    def sensor_fault(self) -> np.ndarray:
        return self.observer.sensor_fault

    def reset(self, u_prev=None) -> None:
        """Forget the past: the next step restarts the observer at its reading, with u_{k−1} = 0, or ``u_prev``: the
        torque acting when the cycle takes over (an arm's interface that ramps from it), from which the first command's
        change is then rate-limited too (with a torque rate limit; else the first command is not)."""
        u0 = None if u_prev is None else as_vector(u_prev, self.n, "u_prev")
        self.observer.clear()
        self.controller.reset()
        self.protection.reset()
        self._u_pair[:] = 0.0
        self.u = self._ua
        if u0 is not None:
            self.u[:] = u0
        self._from_prev = u0 is not None

    @property
    def brake(self) -> bool:
        """Whether the reaction asks for the brakes this period (stop category 0, and 1 once at rest): the arm's
        interface engages them (the simulation's plant models them, ``[plant] brake_torque``)."""
        return self.protection.brake

    def acknowledge(self) -> bool:
        """Let an arm held by a reaction (``resume = "acknowledge"``) return to its task; see
        :meth:`nsmo.control.reaction.Protection.acknowledge`. Returns whether it was accepted."""
        return self.protection.acknowledge()

    def step(self, y, q_d, v_d, a_d, phi_p=None, u_applied=None) -> np.ndarray:
        """One control period: the torque to apply now.

        Args:
            y: Measured joint positions (encoders), rad.
            q_d, v_d, a_d: The nominal reference and its first two derivatives at this sample.
            phi_p: Obstacle side per joint if known, or a callable returning it (evaluated only
                while a flag is up); see :meth:`nsmo.control.reaction.Protection.reference`. Default: with
                ``phi_p = "isolated"`` in the protection, the side of the contact :attr:`isolator` fits to τ̂_d.
            u_applied: The torque the drives actually applied over the last period, if it
                differs from what this cycle commanded (a drive that saturates at its effort
                limit, a torque measured at the joint). The observer's model needs the torque
                that acted: fed the command instead, it would read the difference as a
                disturbance. Default: the last command, :attr:`u`.

        Raises:
            InputError: A vector of the wrong size or not finite (nothing is changed).
        """
        obs, prot = self.observer, self.protection
        mode = prot.mode
        if self._hold_rows is not None:
            self._hold_stiffness(mode)
        if self._fusable and (mode == "track" or mode == "return") and obs.initialized and prot.flagger is self._flagger:
            # The everyday period fused: the observer's sub-step, the band and (no flag up) the law in one compiled
            # call between the Pinocchio calls (nsmo.control._kernels, "the fused period"), bit for bit what the
            # path through the objects' methods below gives. A return after a reaction is fused too: its blended
            # reference replaces the nominal one the law reads, and the bounds of eqs. (35)–(36) act on the law.
            V, X, I = self._obs_buf
            C = self._ctl_buf
            try:      # its signature admits contiguous, writable float64 vectors only (anything else: TypeError)
                code = _kernels.cycle_begin(y, q_d, v_d, a_d, self.u if u_applied is None else u_applied, V, X, I, C)
            except TypeError:
                code = -3
            if code >= 0:                      # else not n finite float numbers each: the checked path below says which
                y = self._reading
                if (code or obs.any_rejected) and not obs.gated(code):   # re-locked: the estimate restarted there
                    return self._command(prot.reference(q_d, v_d, a_d, y, self.estimate,
                                                        self._side if phi_p is None else phi_p, self.u), y, True)
                blend = None if mode == "track" else prot.return_blend(q_d, v_d, a_d, self._ref_rows)
                model, data = self._pin
                M = pin.crba(model, data, y)
                flag = self._quiet(pin.aba(model, data, self._qhat, self._vh, self._tau), M, V, X, *self._flag_buf, C)
                if flag:
                    if flag < 0:
                        obs.diverged(M)
                    ref = prot.respond(q_d, v_d, a_d, y, self.estimate, self._side if phi_p is None else phi_p,
                                       flagged=True)   # a flag came up: the reaction decides the reference
                    return self._command(ref, y, True)
                self.reference = ref = prot.quiet(q_d, v_d, a_d) if mode == "track" else prot.returned(q_d, v_d, a_d,
                                                                                                      blend)
                prev = self.u
                self.u = out = self._ub if prev is self._ua else self._ua
                est = self.estimate
                r = pin.rnea(model, data, est.q, est.v, self._acc)
                u_in = self.u_ctrl = self._u_law
                bounded = self._track_bounded if ref.mode == "track" else prot.bounding
                if bounded:                    # eq. (28), bounded (eqs. 35–36), then the effort limits
                    self._law(r, C, V)
                    u_in = prot.limit(u_in, est, ref.flags, None if self._gravity is None
                                      else pin.computeGeneralizedGravity(*self._gravity, est.q))
                    self.saturated = self.controller.saturate(u_in, self._limit, out)
                else:
                    self.saturated = self._finish(r, C, V, self._limit, out)
                if self._rated:                # the drives' torque-rate limits, from the last command
                    self.saturated |= self.controller.limit_rate(u_in, self._limit, prev, self._rate_dt, out)
                self._from_prev = False
                return out
        try:    # the kernel's signature admits contiguous float64 vectors only (else TypeError)
            ok = (type(y) is _ND and type(q_d) is _ND and type(v_d) is _ND and type(a_d) is _ND
                  and _kernels.vectors_ok(y, q_d, v_d, a_d, self.n))
        except TypeError:
            ok = False
        if not ok:
            # Not four finite float vectors of length n: convert what can be, raise on the rest.
            y, q_d, v_d, a_d = (as_vector(val, self.n, name)
                                for val, name in ((y, "y"), (q_d, "q_d"), (v_d, "v_d"), (a_d, "a_d")))
        if u_applied is not None:
            try:
                ok = type(u_applied) is _ND and _kernels.vectors_ok(u_applied, y, y, y, self.n)   # y: checked above
            except TypeError:
                ok = False
            if not ok:
                u_applied = as_vector(u_applied, self.n, "u_applied")
        started = obs.initialized              # a command was sent before (the rate limit starts from it)
        if started:
            obs.advance(y, self.u if u_applied is None else u_applied)
            y = obs.reading                    # a glitching reading is replaced by the observer's prediction
        else:
            obs.reset(y)
        est = self.estimate
        ref = prot.reference(q_d, v_d, a_d, y, est, self._side if phi_p is None else phi_p, self.u)
        return self._command(ref, y, started)

    def _command(self, ref, y, started: bool) -> np.ndarray:
        """The period's torque for the reference ``ref`` (the protection's, from the observer's estimate): the law,
        the bounds or a reaction's gravity torque, the effort and rate limits."""
        prot, est = self.protection, self.estimate
        if self._hold_rows is not None:        # the mode may have changed this period (a flag came up)
            self._hold_stiffness(prot.mode)
        if prot.released:
            self.controller.reset()            # no integral wind-up carried out of the reaction
        ctl = self.controller
        prev = self.u
        self.u = self._ub if prev is self._ua else self._ua
        if self._reacting and prot.gravity_only:   # stop0, stop1 at rest, float: the gravity-holding torque alone
            u_ctrl = (pin.computeGeneralizedGravity(*self._gravity, est.q) if self._gravity is not None
                      else self._zero)
            self.saturated = bool(np.any(np.abs(u_ctrl) > self._limit))
            np.clip(u_ctrl, -self._limit, self._limit, out=self.u)
            u_in = u_ctrl
        elif prot.bounding:                    # eqs. (35)–(36) about the gravity torque, then the effort limits
            u_ctrl = ctl.advance(ref.q_d, ref.v_d, ref.a_d, est.q, est.v, y, est.tau_d)
            bias = None if self._gravity is None else pin.computeGeneralizedGravity(*self._gravity, est.q)
            u_in = prot.limit(u_ctrl, est, ref.flags, bias)
            self.saturated = ctl.saturate(u_in, self._limit, self.u)
        else:                                  # no bound acts: the law and the effort limits in one call
            self.saturated = ctl.advance_saturate(ref.q_d, ref.v_d, ref.a_d, est.q, est.v, y, est.tau_d,
                                                  self._limit, self.u)
            u_ctrl = u_in = ctl.torque
        if self._rated and (started or self._from_prev):   # the drives' torque-rate limits, from the last command
            self.saturated |= ctl.limit_rate(u_in, self._limit, prev, self._rate_dt, self.u,
                                             unwind=not prot.gravity_only)
        self.u_ctrl, self.reference = u_ctrl, ref
        self._from_prev = False
        return self.u
