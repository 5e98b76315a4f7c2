r"""The simulated plant: the true robot integrated at a finer step than the control period.

The plant obeys eq. (1) with the total joint torque τ = u + τ_d (eq. 2), integrated
by classical RK4 at ``dt / substeps`` with u held over each control period
(zero-order hold, as a real drive does). The controller and the observer only
see :func:`quantize`-d joint positions, like an encoder.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pinocchio as pin

from .._checks import as_vector, fast_vector, positive_scalar
from .._numba import entry_point
from ..errors import InputError
from . import _kernels

_F64 = np.dtype(np.float64)

__all__ = ["Plant", "drive_open_loop", "quantize"]


def quantize(q: np.ndarray, counts_per_rev: float | None) -> np.ndarray:
    """Encoder reading of q: rounded to 2π/counts_per_rev (``None``: exact)."""
    q = np.asarray(q, dtype=float)
    if counts_per_rev is None:
        return q.copy()
    out = np.empty(q.shape)
    _kernels.quantize(np.ascontiguousarray(q), 2 * np.pi / counts_per_rev, out)
    return out


#: Most pieces a plant step is cut into while a fast ball flies (:meth:`Plant.step`).
MAX_SPLIT = 10_000

#: The brakes' holding torque where the URDF gives no effort limit, N m, and their engagement delay, s.
BRAKE_TORQUE, BRAKE_DELAY = 20.0, 0.01


class Plant:
    """The true robot, integrated by RK4.

    Args:
        robot: The :class:`nsmo.Robot` used as the truth (it may differ from the model the
            observer uses, to test robustness).
        dt: Control period, s.
        substeps: RK4 steps per control period. While a ball flies, a step is cut further so that the ball
            moves at most half its contact reach per piece (a swept test: a fast ball cannot pass through a link
            between two evaluations of the contact).
        q0, v0: Initial state.
        torque_limit: The drives' limits (a number or n); the torque is saturated there, as a real
            drive does. Default the URDF's effort limits (none where it gives none).
        brake_torque: The holding torque of each joint's brake, N m (a number or n; default the effort limits,
            and :data:`BRAKE_TORQUE` where the URDF gives none); see :meth:`set_brake`.
        brake_delay: Time from the request to the brakes holding, s (default :data:`BRAKE_DELAY`).

    :attr:`q` and :attr:`v` are read-only views of the state, overwritten by the next
    :meth:`step` (copy them to keep them); assign to them to set the state.
    """

    def __init__(self, robot, dt: float, *, substeps: int = 10, q0=None, v0=None, torque_limit=None,
                 brake_torque=None, brake_delay: float = BRAKE_DELAY):
        self.robot = robot
        self.dt = positive_scalar(dt, "dt")
        if not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise InputError("substeps", f"expected an integer >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.h = self.dt / self.substeps
        n = robot.n
        # All of the integrator's vectors in one buffer, rows as _kernels.plant_stage documents.
        self._B = np.zeros((21, n))
        self._B[20] = robot.tau_max if torque_limit is None else np.broadcast_to(torque_limit, (n,))
        self._B[7], self._B[8] = robot.viscous, robot.coulomb
        self._C = np.concatenate([[self.h, 1.0], 1.0 / robot.coulomb_velocity])     # (h, 1/v_eps, 1/v_c per joint)
        self._qs, self._vs, self._tau = (self._B[i] for i in (2, 3, 4))
        self._no_friction = np.zeros(n)
        #: The events' joint torque at the start of the last period (without the unmodelled friction).
        self.event_torque = np.zeros(n)
        self._events_zero = True
        self._q, self._v = self._B[0].view(), self._B[1].view()   # read-only views of the state
        self._state = self._B[:2].view()
        self._q.flags.writeable = self._v.flags.writeable = self._state.flags.writeable = False
        self._model, self._data = robot.model, robot.model.createData()
        _kernels.warm_up()
        # the RK4 stage on the plant's own buffers and ABA's result, called without numba's dispatcher
        z = np.zeros(n)
        self._stage = entry_point(_kernels.plant_stage, self._B, 0, pin.aba(self._model, self._data, z, z, z), self._C)
        self.q = robot.neutral() if q0 is None else as_vector(q0, n, "q0")
        self.v = np.zeros(n) if v0 is None else as_vector(v0, n, "v0")
        self._brake_setup(brake_torque, brake_delay)
        self.t = 0.0
        self._steps = 0   # t = steps · dt exactly (no drift from adding h), so events start on time

    def _brake_setup(self, brake_torque, brake_delay) -> None:
        n = self.robot.n
        lim = np.where(np.isfinite(self.robot.tau_max), self.robot.tau_max, BRAKE_TORQUE)
        self.brake_torque = lim if brake_torque is None else as_vector(np.broadcast_to(brake_torque, (n,)), n,
                                                                       "brake_torque")
        if np.any(self.brake_torque <= 0):
            raise InputError("brake_torque", f"expected positive holding torques (N m), got {self.brake_torque}")
        self.brake_delay = positive_scalar(brake_delay, "brake_delay", allow_zero=True)
        self._brake_since = None
        self.braking = False
        self._lock = np.full(n, np.nan)            # where each braked joint locked (NaN: not locked)
        self._start = np.zeros((2, n))

    def set_brake(self, requested: bool) -> None:
        """Ask for the brakes (once per control period, before :meth:`step`): they hold ``brake_delay`` s after the
        first request, and release at once when no longer requested.

        A brake is a friction lock: over a period it takes up to B_i·dt/m_ii(q) off the joint's speed (m_ii the
        diagonal of the mass matrix), locks the joint where it stops, and holds it there while holding takes no more
        than its torque B_i (else it slips). Applied after each period's free RK4 step, it is exact at rest and
        needs no stiff integration; the true τ_d of a run's log does not include it.
        """
        if not requested:
            self._brake_since, self.braking = None, False
            self._lock[:] = np.nan
            return
        if self._brake_since is None:
            self._brake_since = self.t
        self.braking = self.braking or self.t - self._brake_since >= self.brake_delay - 1e-12

    def _stick(self, fr, M: np.ndarray) -> None:
        r"""Static friction over the period just integrated (Karnopp's stick band, for the joints together).

        The candidates are the stuck joints and the free ones friction could stop within the period
        (|q̇_i| ≤ H_i (M⁻¹)_ii Δt, H = F_s + load |u|). Holding the set S at rest takes the torques
        :math:`\lambda_S = -((M^{-1})_{SS})^{-1}\dot q_S/\Delta t` (the free step's velocities; the other joints
        move on, their velocities changed by :math:`(M^{-1})_{:S}\lambda_S\Delta t`); while some |λ_i| > H_i the
        one furthest above breaks away and S is solved again. The torques λ go into :attr:`PlantFriction.holding`,
        part of the true disturbance."""
        B, dt = self._B, self.dt
        q, v = B[0], B[1]
        Minv = np.linalg.inv(M)
        hold = fr.hold_torque(B[5])
        S = np.isfinite(fr.lock) | (np.abs(v) <= hold * np.diag(Minv) * dt)
        fr.holding[:] = 0.0
        while S.any():
            idx = np.flatnonzero(S)
            lam = -np.linalg.solve(Minv[np.ix_(idx, idx)], v[idx]) / dt
            excess = np.abs(lam) - hold[idx]
            if excess.max() <= 0:
                v += Minv[:, idx] @ lam * dt
                v[idx] = 0.0
                fr.holding[idx] = lam
                stuck = np.isfinite(fr.lock[idx])
                q[idx[stuck]] = fr.lock[idx[stuck]]
                break
            S[idx[int(np.argmax(excess))]] = False
        fr.lock[~S] = np.nan
        newly = S & ~np.isfinite(fr.lock)
        fr.lock[newly] = q[newly]

    @property
    def state(self) -> np.ndarray:
        """[q; q̇] as one (2, n) read-only view (what a run logs each period)."""
        return self._state

    @property
    def q(self) -> np.ndarray:
        return self._q

    @q.setter
    def q(self, value) -> None:
        self._B[0] = as_vector(value, self.robot.n, "q")

    @property
    def v(self) -> np.ndarray:
        return self._v

    @v.setter
    def v(self, value) -> None:
        self._B[1] = as_vector(value, self.robot.n, "v")

    def step(self, u: np.ndarray, env=None, out: np.ndarray | None = None) -> np.ndarray | None:
        """Advance one control period with torque u held; returns the external torque at its start.

        Args:
            u: Commanded torque (held over the period).
            env: An :class:`nsmo.sim.environment.Environment`, or anything with its plant-side
                protocol: ``z`` (continuous state, integrated with the robot's: the balls),
                ``friction`` (a :class:`~nsmo.sim.environment.PlantFriction`, evaluated in
                compiled code, or ``None``), ``live`` (whether any event may act this period)
                and ``event_torque(t, q, v, z, record) -> (tau, zdot)`` (the events' joint torque,
                called only while ``live``; the first call of the period has ``record=True``), and
                optionally ``stage_torque(t, q, v, z, tau) -> zdot`` (the same torque added into the stage's
                ``tau``, for the period's later stages) and ``balls_live`` (whether z moves this period).
                ``None`` for no external torque.
            out: Where to write the returned torque (a float vector of n; default a new one).

        Returns:
            The environment's joint torque at the start of the period (the true τ_d there: the
            events' torque, also left in :attr:`event_torque`, plus the unmodelled friction),
            or ``None`` without an environment.
        """
        B, C = self._B, self._C
        fr = None if env is None else env.friction
        stick = fr is not None and fr.stick
        if self.braking or stick:
            self._start[:] = B[:2]
        if fr is None:
            level = drag = load = self._no_friction
        else:
            level, drag, load, C[1] = fr.level, fr.drag, fr.load, 1.0 / fr.v_eps
        if out is None:
            out = np.empty(self.robot.n)
        elif type(out) is not np.ndarray or out.dtype is not _F64 or out.shape != (self.robot.n,):
            raise InputError("out", f"expected a float vector of {self.robot.n} to write into, got {out!r}")
        _kernels.plant_start(B, fast_vector(u, self.robot.n, "u"), level, drag, load, C, out)   # out: B row 6
        if env is not None and env.live:
            first_events = self._live_stages(env)
        else:
            first_events = None
            stage, aba, model, data, qs, vs, tau = self._stage, pin.aba, self._model, self._data, self._qs, self._vs, \
                self._tau
            for _ in range(self.substeps):            # the four stages of each RK4 step
                stage(B, 0, aba(model, data, qs, vs, tau), C)
                stage(B, 1, aba(model, data, qs, vs, tau), C)
                stage(B, 2, aba(model, data, qs, vs, tau), C)
                stage(B, 3, aba(model, data, qs, vs, tau), C)
        if stick or self.braking:
            M = self.robot.mass_matrix(self._start[0], self._data)
        if stick:
            self._stick(fr, M)
        if self.braking:
            _kernels.brake_step(B[0], B[1], self._start[0], self._start[1], np.diag(M), self._lock, self.brake_torque,
                                self.dt)
        self._steps += 1
        self.t = self._steps * self.dt
        if env is None:
            return None
        if stick:
            out += fr.holding                  # what static friction held against is part of the true τ_d
        if first_events is not None:
            out += first_events
            self.event_torque[:] = first_events
            self._events_zero = False
        elif not self._events_zero:
            self.event_torque[:] = 0.0
            self._events_zero = True
        return out

    def _live_stages(self, env) -> np.ndarray:
        """The period's RK4 steps while an event may act: the events' torque at every stage (their state z, the
        balls', integrated alongside); returns their torque at the period's start."""
        B, C, h, t0 = self._B, self._C, self.h, self.t
        qs, vs, tau = self._qs, self._vs, self._tau
        stage, aba, model, data = self._stage, pin.aba, self._model, self._data
        z = env.z.copy()
        balls = z.shape[0] > 0 and getattr(env, "balls_live", True)   # else z stands still (ż = 0) this period
        add = getattr(env, "stage_torque", None)       # an environment that adds its torque into the stage's
        if balls:
            Zd, zs_buf = np.empty((4, z.shape[0])), np.empty(z.shape[0])   # the stages' ż, and a stage's state
        first_events = None
        for i in range(self.substeps):
            # A fast ball: the step is cut so that it moves at most half its contact reach per piece (swept test).
            pieces = env.split(z, h) if balls else 1
            if pieces > MAX_SPLIT:
                raise InputError("ball", f"a ball at {pieces * 0.5:.3g} contact reaches per plant step needs {pieces} "
                                 f"pieces per step (at most {MAX_SPLIT}): lower its speed or raise substeps")
            hp = h / pieces
            C[0] = hp
            try:
                for piece in range(pieces):
                    t, zs = t0 + i * h + piece * hp, z
                    for j, c in enumerate((0.0, 0.5 * hp, 0.5 * hp, hp)):
                        if j and balls:                      # the balls' stage state z + c ż (RK4)
                            _kernels.rk4_point(z, Zd[j - 1], c, zs_buf)
                            zs = zs_buf
                        if i == 0 and piece == 0 and j == 0:     # the period's first: its torque recorded
                            ev, zdot = env.event_torque(t, qs, vs, zs, True)
                            first_events = ev.copy()
                            _kernels.add_into(tau, ev)
                        elif add is not None:
                            zdot = add(t + c, qs, vs, zs, tau)
                        else:
                            ev, zdot = env.event_torque(t + c, qs, vs, zs, False)
                            _kernels.add_into(tau, ev)
                        if balls:
                            Zd[j] = zdot
                        stage(B, j, aba(model, data, qs, vs, tau), C)
                    if balls:
                        z_next = np.empty_like(z)
                        _kernels.rk4_combine(z, Zd, hp / 6, z_next)
                        z = z_next
            finally:
                C[0] = h
        env.z = z
        return first_events


class _TimeTorque:
    """Adapter: a joint torque that depends on time only, as an environment."""

    z = np.zeros(0)
    friction = None
    live = True

    def __init__(self, fn: Callable[[float], np.ndarray]):
        self.fn = fn

    def event_torque(self, t, q, v, z, record=False):
        return self.fn(t), z


def drive_open_loop(robot, observer, disturbance: Callable[[float], np.ndarray], duration: float, *,
                    reference: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = None,
                    counts_per_rev: float | None = 2**16, noise_std: float = 0.0, kp: float = 100.0,
                    kd: float = 20.0, substeps: int = 5, seed: int = 0) -> dict[str, np.ndarray]:
    """Run an observer on an arm driven by known torques, the observer not in the loop.

    The torque is a computed-torque PD law on the *true* state towards ``reference``
    (default: hold the neutral pose), so the arm moves without running away while a
    known joint-space ``disturbance(t)`` acts. The observer sees only the encoder
    reading (quantized, plus optional Gaussian noise ``noise_std`` rad) and u.

    Returns:
        Arrays ``t``, ``q``, ``v`` (truth), ``d`` (true τ_d), ``u`` (the torque applied from t on),
        ``qh``, ``vh``, ``dh`` (estimates).
    """
    n = robot.n
    dt = observer.dt
    q0 = robot.neutral() if reference is None else reference(0.0)[0]
    plant = Plant(robot, dt, substeps=substeps, q0=q0)
    rng = np.random.default_rng(seed)
    steps = int(round(duration / dt))
    out = {k: np.zeros((steps, n)) for k in ("q", "v", "d", "u", "qh", "vh", "dh")}
    out["t"] = np.arange(steps) * dt
    u = np.zeros(n)
    hold = (q0, np.zeros(n))
    env = _TimeTorque(disturbance)
    for k in range(steps):
        t = out["t"][k]
        y = quantize(plant.q, counts_per_rev)
        if noise_std > 0:
            y = y + rng.normal(0.0, noise_std, n)
        est = observer.update(y, u)
        qd, vd = hold if reference is None else reference(t)
        e, ed = qd - plant.q, vd - plant.v
        u = robot.mass_matrix(plant.q) @ (kp * e + kd * ed) + robot.nonlinear_effects(plant.q, plant.v)
        d = disturbance(t)
        for key, val in (("q", plant.q), ("v", plant.v), ("d", d), ("u", u), ("qh", est.q), ("vh", est.v),
                         ("dh", est.tau_d)):
            out[key][k] = val
        plant.step(u, env)
    return out
