r"""The simulated plant: the true robot integrated at a finer step than the control period.

The plant obeys eq. (1) with the total joint torque τ = u + τ_d (eq. 2), integrated
by classical RK4 at ``dt / substeps`` with u held over each control period
(zero-order hold, as a real drive does). The controller and the observer only
see :func:`quantize`-d joint positions, like an encoder.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pinocchio as pin

from . import _kernels
from ._checks import as_vector, positive_scalar
from .errors import InputError, NsmoError

__all__ = ["Plant", "RunLog", "drive_open_loop", "quantize", "run_scenario"]


def quantize(q: np.ndarray, counts_per_rev: float | None) -> np.ndarray:
    """Encoder reading of q: rounded to 2π/counts_per_rev (``None``: exact)."""
    q = np.asarray(q, dtype=float)
    if counts_per_rev is None:
        return q.copy()
    out = np.empty(q.shape)
    _kernels.quantize(np.ascontiguousarray(q), 2 * np.pi / counts_per_rev, out)
    return out


class Plant:
    """The true robot, integrated by RK4.

    Args:
        robot: The :class:`nsmo.Robot` used as the truth (it may differ from the model the
            observer uses, to test robustness).
        dt: Control period, s.
        substeps: RK4 steps per control period.
        q0, v0: Initial state.
    """

    def __init__(self, robot, dt: float, *, substeps: int = 10, q0=None, v0=None):
        self.robot = robot
        self.dt = positive_scalar(dt, "dt")
        if not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise InputError("substeps", f"expected an integer >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.h = self.dt / self.substeps
        self.q = robot.neutral() if q0 is None else as_vector(q0, robot.n, "q0")
        self.v = np.zeros(robot.n) if v0 is None else as_vector(v0, robot.n, "v0")
        self.t = 0.0
        self._steps = 0   # t = steps · dt exactly (no drift from adding h), so events start on time

    def step(self, u: np.ndarray, env=None) -> np.ndarray | None:
        """Advance one control period with torque u held; returns the external torque at its start.

        Args:
            u: Commanded torque (held over the period).
            env: An :class:`nsmo.environment.Environment` (or anything with ``z`` and
                ``evaluate(t, q, v, z, record) -> (tau, zdot)``), whose continuous state z (the
                balls) is integrated together with the robot's; ``None`` for no external torque.
                Its first evaluation (at the start of the period) is made with ``record=True``.

        Returns:
            The environment's joint torque at the start of the period (the true τ_d there),
            or ``None`` without an environment.
        """
        fd = self.robot._forward_dynamics
        h, t0 = self.h, self.t
        q, v = self.q.copy(), self.v.copy()
        z = env.z.copy() if env is not None else None
        n = q.shape[0]
        qs, vs = np.empty(n), np.empty(n)
        stage, combine = _kernels.rk4_stage, _kernels.rk4_combine

        first = None

        def f(tt, qq, vv, zz, record=False):
            nonlocal first
            if env is None:
                return fd(qq, vv, u), None
            tau, zdot = env.evaluate(tt, qq, vv, zz, record=record)
            if record:
                first = tau.copy()
            return fd(qq, vv, u + tau), (zdot.copy() if zdot.shape[0] else zdot)

        for i in range(self.substeps):
            t = t0 + i * h
            a1, z1 = f(t, q, v, z, record=i == 0)
            stage(q, v, v, a1, 0.5 * h, qs, vs)
            v2 = vs.copy()
            a2, z2 = f(t + 0.5 * h, qs, vs, None if z is None else z + 0.5 * h * z1)
            stage(q, v, v2, a2, 0.5 * h, qs, vs)
            v3 = vs.copy()
            a3, z3 = f(t + 0.5 * h, qs, vs, None if z is None else z + 0.5 * h * z2)
            stage(q, v, v3, a3, h, qs, vs)
            v4 = vs.copy()
            a4, z4 = f(t + h, qs, vs, None if z is None else z + h * z3)
            combine(q, v, v2, v3, v4, h / 6)
            combine(v, a1, a2, a3, a4, h / 6)
            if z is not None and z.shape[0]:
                z = z + h / 6 * (z1 + 2 * z2 + 2 * z3 + z4)
        self._steps += 1
        self.q, self.v, self.t = q, v, self._steps * self.dt
        if env is not None:
            env.z = z
        return first


class _TimeTorque:
    """Adapter: a joint torque that depends on time only, as an environment."""

    z = np.zeros(0)

    def __init__(self, fn: Callable[[float], np.ndarray]):
        self.fn = fn

    def evaluate(self, t, q, v, z, record=False):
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
        Arrays ``t``, ``q``, ``v`` (truth), ``d`` (true τ_d), ``qh``, ``vh``, ``dh`` (estimates).
    """
    n = robot.n
    dt = observer.dt
    q0 = robot.neutral() if reference is None else reference(0.0)[0]
    plant = Plant(robot, dt, substeps=substeps, q0=q0)
    rng = np.random.default_rng(seed)
    steps = int(round(duration / dt))
    out = {k: np.zeros((steps, n)) for k in ("q", "v", "d", "qh", "vh", "dh")}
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
        u = robot._mass_matrix(plant.q) @ (kp * e + kd * ed) + robot.nonlinear_effects(plant.q, plant.v)
        d = disturbance(t)
        for key, val in (("q", plant.q), ("v", plant.v), ("d", d), ("qh", est.q), ("vh", est.v), ("dh", est.tau_d)):
            out[key][k] = val
        plant.step(u, env)
    return out


# ---------------------------------------------------------------------------- scenario runs


@dataclass
class RunLog:
    """Every signal of a run against time (what Figs. 3–7 plot), as arrays of shape (steps, ...).

    Keys of :attr:`signals`: ``t``; ``q``, ``v`` (truth); ``y`` (encoder reading); ``q_hat``, ``v_hat``, ``tau_d_hat``;
    ``tau_d`` (the true disturbance: environment plus unmodelled friction); ``flags``;
    ``u`` (torque applied), ``u_ctrl`` (before the bounds), ``u_bound``; ``q_ref``, ``v_ref``
    (nominal reference), ``q_cmd``, ``v_cmd`` (the reference after protection);
    ``mode`` (0 track, 1 react, 2 return); ``force`` (one column per event, N or N m);
    ``event_a``, ``event_b`` (steps x events x 3: a rope's tie point and anchor while held,
    a ball's centre once launched, NaN otherwise).
    """

    scenario: str
    protected: bool
    event_names: list
    event_kinds: list
    signals: dict
    labels: list  # per step: Table I label of the most loaded flagged joint, or None
    wall_time_s: float


def run_scenario(scenario, *, protected: bool = True, encoder_noise: float = 0.0, seed: int = 0) -> RunLog:
    """Run a :class:`nsmo.scenario.Scenario` once, with or without the protective reaction.

    Both runs use the same gains, events and friction; without protection the flags are
    still computed (for the metrics) but nothing reacts to them. ``encoder_noise`` adds
    Gaussian noise of that standard deviation (rad) to the quantized readings.
    """
    import time

    from .controller import SlidingModeController
    from .environment import Ball, Environment, PlantFriction, Rope, TorqueEvent
    from .observer import SlidingModeObserver
    from .protection import Protection, ProtectionParams

    sc = scenario
    robot, dt, n = sc.robot, sc.dt, sc.robot.n
    obs = SlidingModeObserver(robot, sc.observer, dt)
    ctl = SlidingModeController(robot, sc.controller, dt)
    pp = dict(sc.protection)
    if not protected:
        pp["strategy"] = 0
    prot = Protection(ProtectionParams(n=n, **pp), dt, tau_max=robot.tau_max)
    geometric = prot.p.geometric   # φ_p from the obstacles' known positions
    events = []
    for e in sc.events:
        e = dict(e)
        kind = e.pop("kind")
        events.append({"rope": Rope, "ball": Ball, "torque": TorqueEvent}[kind](**e))
    friction = PlantFriction(**sc.friction) if sc.friction else None
    env = Environment(robot, events, friction)
    plant = Plant(robot, dt, substeps=sc.substeps, q0=sc.q0)
    steps = int(round(sc.duration / dt))
    m = len(events)
    S = {k: np.zeros((steps, n)) for k in ("q", "v", "y", "q_hat", "v_hat", "tau_d_hat", "tau_d", "u", "u_ctrl",
                                            "u_bound", "q_ref", "v_ref", "q_cmd", "v_cmd")}
    S["t"] = np.arange(steps) * dt
    S["flags"] = np.zeros((steps, n), dtype=bool)
    S["mode"] = np.zeros(steps, dtype=np.int8)
    S["force"] = np.zeros((steps, m))
    S["event_a"] = np.full((steps, m, 3), np.nan)   # drawing points: rope tie point / ball centre
    S["event_b"] = np.full((steps, m, 3), np.nan)   # rope anchor / ball centre
    labels = [None] * steps
    modes = {"track": 0, "react": 1, "return": 2}
    u = np.zeros(n)
    counts = sc.encoder_counts
    rng = np.random.default_rng(seed)
    loaded = robot.gravity_loaded
    gdata = robot.model.createData()
    t0 = time.perf_counter()
    for k in range(steps):
        t = S["t"][k]
        env.discrete_update(t, dt, plant.q, plant.v)
        y = quantize(plant.q, counts)
        if encoder_noise > 0:
            y = y + rng.normal(0.0, encoder_noise, n)
        est = obs.update(y, u)
        qd, vd, ad = sc.reference(t)
        ref = prot.reference(t, qd, vd, ad, y, est, phi_p=(lambda: env.obstacle_side(y)) if geometric else None)
        if prot.released:
            ctl.reset()  # no integral wind-up carried out of the reaction
        u_ctrl = ctl._update(np.concatenate([ref.q_d, ref.v_d]), np.concatenate([ref.v_d, ref.a_d]), est.q, est.v,
                             y, est.tau_d)
        bias = pin.computeGeneralizedGravity(robot.model, gdata, est.q) if loaded else None
        u = prot.limit(u_ctrl, est, ref.flags, bias)
        row = (("q", plant.q), ("v", plant.v), ("y", y), ("q_hat", est.q), ("v_hat", est.v), ("tau_d_hat", est.tau_d),
               ("u", u), ("u_ctrl", u_ctrl), ("u_bound", prot.bound), ("q_ref", qd),
               ("v_ref", vd), ("q_cmd", ref.q_d), ("v_cmd", ref.v_d), ("flags", ref.flags))
        for key, val in row:
            S[key][k] = val
        S["mode"][k] = modes[ref.mode]
        env.geometry(plant.q, S["event_a"][k], S["event_b"][k])
        if prot.flagger.any:
            ratio = np.where(ref.flags, np.abs(est.tau_d) / prot.p.tau_s, -1.0)
            labels[k] = ref.labels[int(np.argmax(ratio))] if protected else None
        S["tau_d"][k] = plant.step(u, env)   # the environment's torque at t_k, from the step's first stage
        S["force"][k] = env.forces
        if not _kernels.all_finite(plant.q, plant.v):
            raise NsmoError(f"scenario '{sc.name}': the simulated plant diverged at t = {t:.3f} s "
                            "(contact too stiff for the plant step? raise 'substeps')")
    wall = time.perf_counter() - t0
    return RunLog(sc.name, protected, [e.name for e in events], [e.kind for e in events], S, labels, wall)
