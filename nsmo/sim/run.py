"""A scenario run once: the protected control cycle closed around the simulated plant, every signal logged.

:func:`run_scenario` runs :class:`nsmo.ControlCycle` at the scenario's period against a
:class:`~nsmo.sim.plant.Plant` and the scenario's :class:`~nsmo.sim.environment.Environment`
(ropes, balls, torque events, unmodelled friction); the cycle sees only the encoder
reading. The :class:`RunLog` holds what Figs. 3–7 plot.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..control import MODE_CODES, ControlCycle
from .._numba import entry_point
from ..errors import NsmoError
from . import _kernels
from .environment import Environment, PlantFriction
from .plant import Plant

__all__ = ["RunLog", "run_scenario"]


@dataclass
class RunLog:
    """Every signal of a run against time (what Figs. 3–7 plot), as arrays of shape (steps, ...): each a named
    attribute (``log.q``, ``log.tau_d_hat``, ...), and all of them in :attr:`signals` by name.

    The signals: ``t``; ``q``, ``v`` (truth); ``y`` (encoder reading); ``q_hat``, ``v_hat``, ``tau_d_hat``;
    ``rejected`` (the encoder reading rejected by the observer's innovation gate, per joint);
    ``tau_d`` (the true disturbance: environment plus unmodelled friction, plus, with a ``[plant]``
    table, the torque the model lacks at the plant's state, τ_model(q, q̇, q̈) − τ_plant(q, q̇, q̈));
    ``tau_env`` (the events' joint torque alone: what a rope or a ball exerts); ``flags``;
    ``u`` (torque applied), ``u_ctrl`` (before the bounds), ``u_bound``; ``q_ref``, ``v_ref``
    (nominal reference), ``q_cmd``, ``v_cmd`` (the reference after protection);
    ``mode`` (0 track, 1 react, 2 return, 3 hold: a reaction of :mod:`nsmo.control.safety` done, waiting for
    acknowledgement); ``brake`` (the brakes requested: stop categories 0 and 1); ``force`` (one column per event, N or N m);
    ``event_a``, ``event_b`` (steps x events x 3: a rope's tie point and anchor while held,
    a ball's centre once launched, NaN otherwise); ``contact_point``, ``contact_force`` (steps x events x 3: where each
    event touches the arm and the force there, world axes, m and N, NaN while it does not: the truth contact isolation
    is judged against).
    """

    scenario: str
    protected: bool
    event_names: list
    event_kinds: list
    signals: dict
    labels: list  # per step: Table I label of the most loaded flagged joint, or None
    wall_time_s: float


#: The signals of a :class:`RunLog` (its docstring says what each is).
SIGNALS = ("t", "q", "v", "y", "q_hat", "v_hat", "tau_d_hat", "rejected", "tau_d", "tau_env", "flags", "u", "u_ctrl",
           "u_bound", "q_ref", "v_ref", "q_cmd", "v_cmd", "mode", "brake", "force", "event_a", "event_b", "contact_point",
           "contact_force")
for _name in SIGNALS:
    setattr(RunLog, _name, property(lambda log, key=_name: log.signals[key],
                                    doc=f"The ``{_name}`` signal (see :class:`RunLog`)."))
del _name


def run_scenario(scenario, *, protected: bool = True, encoder_noise: float = 0.0, seed: int = 0,
                 progress=None) -> RunLog:
    """Run a :class:`nsmo.sim.Scenario` once, with or without the protective reaction.

    Both runs use the same gains, events and friction; without protection the flags are
    still computed (for the metrics) but nothing reacts to them. ``encoder_noise`` adds
    Gaussian noise of that standard deviation (rad) to the quantized readings. ``progress``, if
    given, is called with the fraction done about a hundred times (e.g. :class:`nsmo._progress.Progress`).
    """
    sc = scenario
    robot, dt, n = sc.robot, sc.dt, sc.robot.n
    pp = sc.protection if protected else sc.protection.replace(strategy=0)
    cycle = ControlCycle(robot, sc.observer, sc.controller, pp, dt, torque_rate_limit=sc.torque_rate_limit)
    events = [copy.deepcopy(e) for e in sc.events]        # a run binds and changes its own copies
    truth = sc.true_robot            # the [plant] table's robot, or the model itself
    env = Environment(truth, events, PlantFriction(**sc.friction) if sc.friction else None)
    brakes = {k: sc.plant[k] for k in ("brake_torque", "brake_delay") if sc.plant and k in sc.plant}
    plant = Plant(truth, dt, substeps=sc.substeps, q0=sc.q0, **brakes)
    steps = int(round(sc.duration / dt))
    S = _allocate(steps, n, len(events), dt, sc.reference)
    labels = [None] * steps
    t0 = time.perf_counter()
    plant_log = _simulate(sc, cycle, env, plant, S, labels, protected=protected, encoder_noise=encoder_noise,
                          seed=seed, progress=progress)
    wall = time.perf_counter() - t0
    if progress is not None:
        progress(1.0)
    track = S["mode"] == 0              # tracking: the command is the nominal reference
    S["q_cmd"][track], S["v_cmd"][track] = S["q_ref"][track], S["v_ref"][track]
    S["q"], S["v"] = np.ascontiguousarray(plant_log[:, 0]), np.ascontiguousarray(plant_log[:, 1])
    return RunLog(sc.name, protected, [e.name for e in events], [e.kind for e in events], S, labels, wall)




_BLOCK = ("y", "q_hat", "v_hat", "tau_d_hat", "u", "u_ctrl")     # the signals of _kernels.log_period's block


def _allocate(steps: int, n: int, m: int, dt: float, reference) -> dict:
    """Every signal of a run, allocated once (the nominal reference, known in advance, filled in)."""
    S = {"t": np.arange(steps) * dt}
    S["q_ref"], S["v_ref"], S["a_ref"] = reference.sample(S["t"])
    for k in ("y", "q_hat", "v_hat", "tau_d_hat", "tau_d", "tau_env", "u", "u_ctrl", "q_cmd", "v_cmd"):
        # y, q̂, q̂̇, τ̂_d, u and u_ctrl are logged as one block (_simulate), their places kept here
        S[k] = None if k in _BLOCK else np.zeros((steps, n))
    S["u_bound"] = np.full((steps, n), np.inf)
    S["flags"] = np.zeros((steps, n), dtype=bool)
    S["rejected"] = np.zeros((steps, n), dtype=bool)
    S["mode"] = np.zeros(steps, dtype=np.int8)
    S["brake"] = np.zeros(steps, dtype=bool)
    S["force"] = np.zeros((steps, m))
    S["event_a"] = np.full((steps, m, 3), np.nan)   # drawing points: rope tie point / ball centre
    S["event_b"] = np.full((steps, m, 3), np.nan)   # rope anchor / ball centre
    S["contact_point"] = np.full((steps, m, 3), np.nan)
    S["contact_force"] = np.full((steps, m, 3), np.nan)
    return S


def _plausible(truth) -> np.ndarray:
    """Plausible plant states: within the position limits widened by one range (or 100 rad / m where none), and
    below 10 times the velocity limit (or 100 rad/s); rows lower, upper, speed."""
    span = np.where(np.isfinite(truth.q_max - truth.q_min), truth.q_max - truth.q_min, np.inf)
    return np.vstack([np.where(np.isfinite(span), truth.q_min - span, -100.0),
                      np.where(np.isfinite(span), truth.q_max + span, 100.0),
                      np.where(np.isfinite(truth.v_max), 10 * truth.v_max, 100.0)])


def _implausible(sc, robot, plant, t: float, j: int) -> None:
    raise NsmoError(f"scenario '{sc.name}': the simulated plant left the physically plausible at t = {t:.3f} s "
                    f"(joint '{robot.joint_names[j]}': q = {plant.q[j]:.4g}, v = {plant.v[j]:.4g}; an event's "
                    "force or torque too large for the arm, or a contact too stiff for the plant step: "
                    "lower the event, or raise 'substeps')")


def _simulate(sc, cycle, env, plant, S, labels, *, protected, encoder_noise, seed, progress) -> np.ndarray:
    """The closed loop, period by period, every signal written into ``S`` and ``labels``; returns the plant's
    (q, q̇) per period."""
    robot, dt, n = sc.robot, sc.dt, sc.robot.n
    prot, est, obs, flagger = cycle.protection, cycle.estimate, cycle.observer, cycle.protection.flagger
    truth = sc.true_robot
    bounds = _plausible(truth)
    model_error = sc.plant_robot is not None
    truth_data, model_data = truth.model.createData(), robot.model.createData()
    ts = S["t"]
    steps = ts.shape[0]
    # y, q̂, q̂̇, τ̂_d, u, u_ctrl and the plant's (q, q̇) per period, logged by one compiled call (split below)
    L, flags = np.zeros((steps, 8, n)), S["flags"]
    ref_q, ref_v, ref_a = S["q_ref"], S["v_ref"], S.pop("a_ref")
    tau_d, tau_env, mode_log = S["tau_d"], S["tau_env"], S["mode"]
    q_cmd, v_cmd, u_bound = S["q_cmd"], S["v_cmd"], S["u_bound"]
    counts = sc.encoder_counts
    rng = np.random.default_rng(seed)
    step_sign = 2 * np.pi / counts if counts is not None else 0.0     # 0: the exact position
    reading = np.zeros(n)                  # the encoder's reading, overwritten each period
    y = reading
    state = plant.state
    read = entry_point(_kernels.encoder_read, state, step_sign, bounds, reading)   # its arguments never change
    log_quiet = quiet_torque = quiet_flags = None     # the log's kernel for the everyday period, fixed below
    side = (lambda: env.obstacle_side(y)) if prot.p.geometric else None   # φ_p from the obstacles' known positions
    brakes = prot.safety is not None             # only the stop categories engage the brakes
    tick = max(1, steps // 100)
    plant_q, plant_v = plant.q, plant.v          # read-only views of the plant's state
    bounded = prot.bounding                      # while tracking the bounds act always or never
    for k, t in enumerate(ts.tolist()):
        if progress is not None and k % tick == 0:
            progress(k / steps)
        j = read(state, step_sign, bounds, reading)   # the state the last step left, checked
        if j >= 0:
            _implausible(sc, robot, plant, ts[k - 1] if k else 0.0, j)
        env.discrete_update(t, dt, plant_q, plant_v)
        live = env.live
        y = reading if encoder_noise <= 0 else reading + rng.normal(0.0, encoder_noise, n)
        u = cycle.step(y, ref_q[k], ref_v[k], ref_a[k], side)
        ref = cycle.reference
        u_ctrl, ref_flags = cycle.u_ctrl, ref.flags
        if u_ctrl is quiet_torque and ref_flags is quiet_flags:   # the objects of the first period: the law's torque,
            log_quiet(L, k, y, est.q, est.v, est.tau_d, u, u_ctrl, state, ref_flags, flags)   # no flag (their types)
        else:
            _kernels.log_period(L, k, y, est.q, est.v, est.tau_d, u, u_ctrl, state, ref_flags, flags)
            if log_quiet is None:
                quiet_torque, quiet_flags = u_ctrl, ref_flags
                log_quiet = entry_point(_kernels.log_period, L, k, y, est.q, est.v, est.tau_d, u, u_ctrl, state,
                                        ref_flags, flags)
        if obs.any_rejected:
            S["rejected"][k] = obs.rejecting
        if ref.mode != "track":
            mode_log[k] = MODE_CODES[ref.mode]
            _kernels.log_reference(q_cmd, v_cmd, u_bound, k, ref.q_d, ref.v_d, prot.bound, prot.bounding)
        elif bounded:
            u_bound[k] = prot.bound
        if live:
            env.geometry(plant.q, S["event_a"][k], S["event_b"][k])
        if flagger.any and protected:
            ratio = np.where(ref.flags, np.abs(est.tau_d) / prot.p.tau_s, -1.0)
            labels[k] = ref.labels[int(np.argmax(ratio))]
        if brakes:
            S["brake"][k] = cycle.brake
            plant.set_brake(S["brake"][k])
        if model_error:                      # what the model lacks at this state: τ_model(q, q̇, q̈) − (u + τ_env)
            q_now, v_now = plant.q.copy(), plant.v.copy()
        plant.step(u, env, tau_d[k])         # the environment's torque at t_k, from the step's first stage
        if live:
            tau_env[k] = plant.event_torque
        if model_error:
            applied = u + tau_d[k]
            acc = pin.aba(truth.model, truth_data, q_now, v_now, applied - truth.friction_torque(v_now))
            tau_d[k] += (pin.rnea(robot.model, model_data, q_now, v_now, acc) + robot.friction_torque(v_now)
                         - applied)
        if live:
            S["force"][k] = env.forces
            env.contacts(L[k, 6], S["contact_point"][k], S["contact_force"][k])
    j = _kernels.implausible(plant.q, plant.v, bounds)
    if j >= 0:
        _implausible(sc, robot, plant, ts[-1], j)
    for i, key in enumerate(_BLOCK):
        S[key] = np.ascontiguousarray(L[:, i])
    return L[:, 6:8]
