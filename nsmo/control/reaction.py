r"""The protective reaction to strong disturbances (paper Section III.C, eqs. 33–39, Table I).

Used once per control period after the observer, with the flag of :mod:`nsmo.detect.flag` (Fig. 5) and the
parameters of :class:`nsmo.detect.params.ProtectionParams`:

* **Strategy 1** (eqs. 35–36): the torque is saturated at
  :math:`u_{\delta,i} = \delta_i e^{-|k_i\hat\tau_{d,i}|}`, :math:`\tilde u_i = \mathrm{sat}(u_i, u_{\delta,i})`.
* **Strategy 2** (eqs. 37–39 and Table I): when
  the obstacle's side :math:`\varphi_{p,i}` is known, the desired trajectory is replaced
  by :math:`\tilde q_d = q + \int_t^{t+\Delta t}\dot{\tilde q}_d\,dt` with
  :math:`\dot{\tilde q}_{d,i} = l_{s,i}\dot{\hat q}_i e^{k_{s,i}(|\hat\tau_{d,i}| - \tau_{s,i})}`
  on strong joints, and the torque is bounded as in Strategy 1. Remark 1: a joint
  whose estimated velocity is (nearly) zero falls back to Strategy 1.

:class:`Protection` combines them and also returns the robot to the original
trajectory after the disturbance ends: the reference is a cubic Hermite blend from
the state at release to the nominal trajectory over ``return_time`` (position and
velocity continuous, so no step in the reference), with the torque bounds kept
during the blend (so no torque spike beyond them).

With ``strategy`` one of the reactions of :mod:`nsmo.control.safety` (the stop categories, retract, float,
admittance; not in the paper), the flag starts that reaction instead, and no bound of eq. (36) acts. Once the
flag has fallen and the reaction's motion is over, ``resume = "auto"`` returns to the task by the same blend;
``"acknowledge"`` holds (mode ``"hold"``) until :meth:`Protection.acknowledge`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._checks import positive_scalar
from ..detect import ProtectionParams
from . import _kernels
from .safety import SafetyReaction

__all__ = ["MODES", "MODE_CODES", "Protection", "ProtectionOutput"]

#: The modes of :attr:`ProtectionOutput.mode`, in the order of the codes a run's or a drive's log records (0-3).
MODES = ("track", "react", "return", "hold")
MODE_CODES = {name: code for code, name in enumerate(MODES)}

PUSH, PULL = "ball pushing", "rope pulling"
_output = tuple.__new__
_LABELS = (None, PUSH, PULL)   # the label codes of nsmo.control._kernels.react_step


class ProtectionOutput(NamedTuple):
    """What :meth:`Protection.reference` returns for one control period."""

    q_d: np.ndarray
    v_d: np.ndarray
    a_d: np.ndarray
    flags: np.ndarray
    mode: str           # "track", "react", "return", or "hold" (a reaction of nsmo.control.safety, done, waiting)
    labels: list


class Protection:
    """The protective reaction of Section III.C for n joints.

    Per control period: :meth:`reference` (after the observer, before the controller)
    gives the reference the controller should track and the flags; :meth:`limit`
    (after the controller) bounds the torque. With a reaction of :mod:`nsmo.control.safety`, :attr:`gravity_only`
    and :attr:`brake` say what the command is this period.

    Args:
        params: The thresholds and the reaction.
        dt: Control period, s.
        tau_max: The effort limits the bounds rise to during a return (default none).
        v_max: The velocity limits Strategy 2's yield and retract keep to (default none).
    """

    def __init__(self, params: ProtectionParams, dt: float, tau_max: np.ndarray | None = None,
                 v_max: np.ndarray | None = None):
        self.p = params
        # Where the bounds end up at the end of a return: the effort limits (or 10 δ where none).
        lim = np.full(params.n, np.inf) if tau_max is None else np.asarray(tau_max, dtype=float)
        self.tau_max = np.where(np.isfinite(lim), np.maximum(lim, params.delta), 10 * params.delta)
        self.dt = dt = positive_scalar(dt, "dt")
        self.flagger = params.flag(dt)
        self.mode = "track"
        self._return_t = 0.0
        self._return_from = np.zeros((2, params.n))   # where the return starts from: (q̂ − q_d, q̂̇ − q̇_d)
        self._no_bound = np.full(params.n, np.inf)
        self._no_bound.flags.writeable = False
        self.bound = self._no_bound
        self.released = False
        self._no_labels = [None] * params.n
        self._no_flags = np.zeros(params.n, dtype=bool)
        self._no_flags.flags.writeable = False
        # Row 5: the joints' velocity limits, which eq. (39)'s yield never exceeds (inf where the URDF gives none).
        vlim = np.full(params.n, np.inf) if v_max is None else np.asarray(v_max, dtype=float)
        self._R = np.vstack([params.tau_s, np.abs(params.k_s), params.delta, params.k, self.tau_max,
                             np.where(np.isfinite(vlim) & (vlim > 0), vlim, np.inf)])
        self._mask_mode = {"any": 0, "flagged": 1, "always": 2}[params.bounds]
        self._codes = np.zeros(params.n, dtype=np.int8)
        self._unused = np.zeros((3, params.n))
        self._unused_rows = np.zeros((3, params.n))
        self._blend = np.zeros((3, params.n))      # a return's reference (return_blend)
        self._no_bias = np.zeros(params.n)
        # With a centred band the reaction measures the disturbance from its centre: τ̂_d − b(t).
        self._centred = params.centred
        self._tau_c = np.zeros(params.n)
        self.safety = None if params.reaction is None else SafetyReaction(params, dt, v_max)
        # Strategies 1 and 2 bound the torque while a flag is up or a return lasts, or always (bounds = "flagged",
        # "always": :attr:`bounding`)
        self._bounds = params.strategy in (1, 2)
        self._bounds_always = self._bounds and params.bounds != "any"
        #: A callable giving the isolated contact's joint torque (or ``None``), which retract and admittance then
        #: follow instead of τ̂_d (set by :class:`nsmo.ControlCycle` with ``phi_p = "isolated"``).
        self.contact_torque = None

    def _contact(self, tau_d: np.ndarray) -> np.ndarray:
        """The disturbance the reaction acts on: τ̂_d, or τ̂_d − b(t) with a centred dynamic band (what the model
        gets wrong on every motion is not a contact)."""
        if not self._centred:
            return tau_d
        np.subtract(tau_d, self.flagger.centre, out=self._tau_c)
        return self._tau_c

    def reset(self) -> None:
        """Back to tracking with every flag down (a new run)."""
        self.flagger.reset()
        self.mode, self._return_t = "track", 0.0
        self._return_from[:] = 0.0
        self.bound, self.released, self._ack = self._no_bound, False, False

    @property
    def bounding(self) -> bool:
        """Whether :meth:`limit` bounds anything this period (else it returns u as it is)."""
        return self._bounds_always or (self._bounds and self.mode != "track")

    @property
    def gravity_only(self) -> bool:
        """Whether the command is the gravity-holding torque G(q̂) alone this period (stop0; stop1 once at rest;
        float while the push lasts)."""
        return self.safety is not None and self.mode in ("react", "hold") and self.safety.gravity_only

    @property
    def brake(self) -> bool:
        """Whether the brakes are to be engaged this period (stop0; stop1 once at rest)."""
        return self.safety is not None and self.mode in ("react", "hold") and self.safety.brake

    def acknowledge(self) -> bool:
        """Let an arm a reaction holds (mode ``"hold"``, ``resume = "acknowledge"``) return to the task: the
        brakes release and the reference blends back to the nominal one, as after Strategies 1 and 2. Refused
        (returns False, nothing changes) while a flag is up or when nothing is held."""
        if self.mode != "hold" or self.flagger.any:
            return False
        self._ack = True
        return True

    def reference(self, q_d, v_d, a_d, q_meas, estimate, phi_p=None, u=None) -> ProtectionOutput:
        """The reference to track this period, given the nominal one and the observer's estimate (the reaction
        does not depend on the time).

        Args:
            q_d, v_d, a_d: Nominal reference position, velocity, acceleration.
            q_meas: Measured joint positions (the q of eq. 38).
            estimate: The observer's :class:`nsmo.Estimate`.
            phi_p: Obstacle side per joint if known now (overrides ``params.phi_p``), or a
                callable returning it (or ``None``), evaluated only when a flag is up.
            u: The torque of the last period (for a dynamic threshold's c_u term).
        """
        self.flagger.update(estimate.tau_d, estimate.v, a_d, u)
        return self.respond(q_d, v_d, a_d, q_meas, estimate, phi_p)

    def quiet(self, q_d, v_d, a_d) -> ProtectionOutput:
        """The everyday period, for a loop that has advanced :attr:`flagger` itself (a compiled band fused with the
        observer's kernels, :class:`nsmo.ControlCycle`) and found no flag up while tracking: the nominal reference."""
        self.flagger.any = self.released = False
        return _output(ProtectionOutput, (q_d, v_d, a_d, self._no_flags, "track", self._no_labels))  # tuple.__new__

    def respond(self, q_d, v_d, a_d, q_meas, estimate, phi_p=None, flagged=None) -> ProtectionOutput:
        """:meth:`reference` once :attr:`flagger` has been advanced for this sample (by :meth:`reference`, or by a
        loop that runs its kernel itself: then ``flagged`` says whether a flag is up)."""
        p = self.p
        if flagged is not None:
            self.flagger.any = flagged
        strong = self.flagger.any
        self.released = False
        if not strong and self.mode == "track":        # the everyday period: nothing to do (tuple.__new__: the
            return _output(ProtectionOutput, (q_d, v_d, a_d, self._no_flags, "track", self._no_labels))  # fast way)
        if self.safety is not None and (self.mode != "return" or strong):
            out = self._safety_reference(q_d, v_d, a_d, q_meas, estimate, strong)
            if out is not None:                         # else the reaction handed back: the return below
                return out
        flags = self.flagger.flags.copy()
        side = p.phi_p
        if phi_p is not None and strong:
            known = phi_p() if callable(phi_p) else phi_p
            if known is not None:
                side = np.asarray(known, dtype=float)
        labels = self._no_labels
        yielding = strong and p.strategy == 2
        out = np.empty((3, p.n)) if yielding else None
        if strong:
            # Table I (labels where flagged) and, for Strategy 2, eqs. (38)–(39): q̇̃_d held over
            # [t, t + Δt]. Joints not reacting (weak, or at rest: Remark 1) hold their measured
            # position with bounded torque, so they do not keep driving into the contact along
            # the nominal path. Table I read row by row: l_s,i = sgn τ̂_d,i sgn q̂̇_i, k_s,i = l_s,i |k_s,i|, the label
            # "ball pushing" where sgn φ_p,i = sgn τ̂_d,i, else "rope pulling"; eq. (39)'s exponent is capped at 5
            # (a 150-fold speed-up at most). (Compiled: nsmo.control._kernels.react_step.)
            codes = self._codes
            if self.flagger.dynamic:
                self._R[0] = self.flagger.threshold          # eq. (39) measures |τ̂_d| against this sample's τ_s
            _kernels.react_step(self._contact(estimate.tau_d), estimate.v, side, flags, q_meas, self._R, p.v_zero,
                                p.delta_t, yielding, out if yielding else self._unused, codes)
            labels = [_LABELS[c] for c in codes]
        if p.strategy == 0:
            return ProtectionOutput(q_d, v_d, a_d, flags, "track", labels)
        if strong:
            self.mode = "react"
            if yielding:
                return ProtectionOutput(out[0], out[1], out[2], flags, "react", labels)
            return ProtectionOutput(q_d, v_d, a_d, flags, "react", labels)
        if self.mode == "react":                                     # the last flag just fell
            self._start_return(estimate, q_d, v_d)
        if self.mode == "return":
            return self.returned(q_d, v_d, a_d, self.return_blend(q_d, v_d, a_d), flags)
        return ProtectionOutput(q_d, v_d, a_d, flags, "track", labels)

    def return_blend(self, q_d, v_d, a_d, rows=None) -> np.ndarray | None:
        """The reference of the next period of a return (mode ``"return"``), nothing changed: rows (q, q̇, q̈) of the
        cubic Hermite blend from where the reaction left the arm back to the nominal (q_d, q̇_d, q̈_d), also written
        into ``rows`` if given (a loop's own copy of the reference); ``None`` if the return ends with this period
        (the nominal reference then)."""
        T = self.p.return_time
        s = min((self._return_t + self.dt) / T, 1.0) if T > 0 else 1.0     # _return_s() after the period's step
        if s >= 1.0:
            return None
        out = self._blend                                         # overwritten by the next period's
        _kernels.return_step(q_d, v_d, a_d, self._return_from, s, T, out, self._unused_rows if rows is None else rows)
        return out

    def returned(self, q_d, v_d, a_d, blend, flags=None) -> ProtectionOutput:
        """A period of a return with no flag up, for a loop that has advanced :attr:`flagger` itself (or for
        :meth:`respond`): the return moves on by one period, to the reference :meth:`return_blend` gave (``blend``),
        or, with ``None``, ends (tracking again, on the nominal reference)."""
        if flags is None:                                 # the loop's call, no flag up (respond has done this, and
            self.flagger.any = self.released = False      # may have begun the return this period: released stays)
            flags = self._no_flags
        self._return_t += self.dt
        if blend is None:
            self.mode = "track"
            self.bound = self._no_bound                   # what limit() records while it bounds nothing
            return _output(ProtectionOutput, (q_d, v_d, a_d, flags, "track", self._no_labels))
        return _output(ProtectionOutput, (blend[0], blend[1], blend[2], flags, "return", self._no_labels))

    def _safety_reference(self, q_d, v_d, a_d, q_meas, estimate, strong: bool) -> ProtectionOutput | None:
        """A period of a reaction of :mod:`nsmo.control.safety`: begun at the flag (from tracking or a return),
        stepped while it lasts, then held, or handed back to the task (``resume = "auto"``, or once acknowledged):
        ``None``, and :meth:`reference` goes on with the return, as after Strategies 1 and 2."""
        sr, p = self.safety, self.p
        flags = self.flagger.flags.copy() if strong else self._no_flags
        tau_c = self._contact(estimate.tau_d)
        begin = self.mode in ("track", "return") or (strong and self.mode == "hold" and sr.kind in ("retract", "float",
                                                                                                  "admittance"))
        # with phi_p = "isolated": the identified contact's direction, not the estimate's noise (retract reads it when
        # it begins, admittance every period while the flag is up)
        if strong and self.contact_torque is not None and (sr.kind == "admittance" or begin and sr.kind == "retract"):
            fitted = self.contact_torque()
            if fitted is not None:
                tau_c = fitted
        if begin:
            sr.begin(q_meas, estimate.v, tau_c)         # a new push on a held arm: yield (or retract) again
            self.mode, self.released, self._ack = "react", True, False
        ref = sr.step(tau_c, strong)
        if self.mode == "react" and not strong and sr.done:
            if p.resume_mode == "acknowledge" and sr.kind in ("float", "admittance") and not sr.brake:
                sr.hold(estimate.q, estimate.v)            # stop where the push left the arm, and hold there
            self.mode = "hold"
        if self.mode == "hold" and (p.resume_mode == "auto" or self._ack) and not strong and sr.done:
            self._start_return(estimate, q_d, v_d)
            return None
        return ProtectionOutput(ref[0], ref[1], ref[2], flags, self.mode, self._no_labels)   # views: next step's

    def _start_return(self, estimate, q_d, v_d) -> None:
        """The reaction is over: blend back to the nominal reference from where the arm is (its estimated state),
        not from the last reaction reference, which may point away at the yield speed."""
        self.mode, self.released, self._return_t = "return", True, 0.0
        np.subtract(estimate.q, q_d, out=self._return_from[0])
        np.subtract(estimate.v, v_d, out=self._return_from[1])

    def _return_s(self) -> float:
        """Progress s ∈ [0, 1] of the return blend."""
        T = self.p.return_time
        return min(self._return_t / T, 1.0) if T > 0 else 1.0

    def limit(self, u: np.ndarray, estimate, flags: np.ndarray, bias: np.ndarray | None = None) -> np.ndarray:
        """Apply eqs. (35)–(36) where ``params.bounds`` says; records the bounds in :attr:`bound`.

        Args:
            u: The controller's torque (eq. 28).
            estimate: The observer's estimate (its τ̂_d sets the bounds; with a centred dynamic band,
                τ̂_d − b(t)).
            flags: This period's flags.
            bias: Torque the bounds are centred on, normally the gravity torque G(q̂): on an
                arm that carries its own weight, saturating the *total* torque at a few N m
                would drop the arm. The paper's arm has G = 0, where ũ = sat(u) exactly as
                eq. (35); with a bias, ũ = bias + sat(u − bias).
        """
        p = self.p
        if not self.bounding:
            self.bound = self._no_bound
            return u
        # Eq. (36) on the joints params.bounds selects; during a return the bound rises from u_δ to
        # the effort limit (smoothstep), handing authority back continuously so the torque never
        # jumps past the bound in force. Then eq. (35) about the bias. (Compiled: nsmo.control._kernels.bound_step.)
        s_return = self._return_s() if self.mode == "return" else -1.0
        out, bound = np.empty(p.n), np.empty(p.n)
        _kernels.bound_step(u, self._contact(estimate.tau_d), flags, self._no_bias if bias is None else bias, self._R,
                            self._mask_mode, s_return, out, bound)
        self.bound = bound
        return out
