r"""The live loop: one :class:`~nsmo.ControlCycle` per period on an arm's interface (``nsmo drive``).

Per state the arm sends, :func:`drive`

1. measures the time since the last state on the **robot's clock** (a real arm's: k ≥ 2 periods when the loop
   missed a deadline, the last command having been held over all of them). The observer then integrates the time
   that passed: k − 1 extra steps (eqs. 12–18) on the readings interpolated between the two states and the held
   torque, then the cycle's own step;
2. runs the cycle (observer → flags of Fig. 5 → reaction, Strategies 1/2 → sliding mode controller → bounds and
   effort limits) against the target: a trajectory (``nsmo excite``'s CSV) or the pose held;
3. limits the torque's rate to the arm's (the FR3: 1000 N m/s) and its size to the arm's limits, and sends it; the
   torque that was sent is what the observer is told acted (``u_applied``), not what the controller wanted, and
   :attr:`~nsmo.live.interface.Arm.latency` periods later where the arm applies a write that much later (a torque
   ramp read against the wrong period is a disturbance: 2.3 N m on an FR3's joint 2 as a trajectory starts). An arm
   that carries its own weight (a Franka in torque control) adds a gravity torque of its own model to what it is
   sent (:meth:`~nsmo.live.interface.Arm.gravity`): the loop sends u − that, and counts what was sent plus it as
   what acted. The loop's model stays complete (with gravity), the log holds each joint's whole torque (which
   ``nsmo identify`` fits), and what the arm's model lacks (a load it was not told about) shows in τ̂_d;
4. keeps the flags down for the start-up, :data:`STARTUP` s or 3/ω if longer: the observer starts at rest with
   f̂_d = 0 wherever the arm is, and the arm passes from whatever held it to the loop's torque (rate-limited from
   zero), so the first milliseconds are the start's own transient, not a contact (offline calibration skips its
   first second likewise);
5. records every signal into preallocated arrays (the loop allocates almost nothing per period), with Python's
   garbage collector off, so that a collection never lands in a period.

The loop stops at the end of
the target, on Ctrl-C or SIGTERM, on a sensor fault (the observer's innovation gate rejecting a joint's readings,
:class:`~nsmo.SlidingModeObserver`), or when the arm ends the session (a reflex, a lost connection); in every case the
arm is told to stop (it holds its pose) and what was recorded up to then is returned, with the reason.
"""

from __future__ import annotations

import gc
import signal
import time
from dataclasses import dataclass

import numpy as np

from ..control import MODE_CODES, ControlCycle
from ..design import design_controller, design_observer
from ..detect import ProtectionParams
from ..errors import ArmError, ConfigError, NsmoError
from . import _kernels
from .interface import ArmState

__all__ = ["DriveLog", "Target", "drive", "MAX_DURATION", "STARTUP", "START_TOLERANCE"]

#: The longest drive, s (an hour at 1 kHz: 3.6 M periods of records).
MAX_DURATION = 3600.0
#: How far a trajectory may start from the arm's pose, rad (or m): farther, and the first period would jump.
START_TOLERANCE = 0.05
#: The shortest start-up during which the flags are kept down, s (module docstring).
STARTUP = 0.1


class Target:
    """What the arm should do, sampled on the loop's period: (q_d, q̇_d, q̈_d) per period, held at the last sample
    (at rest) after the end. :meth:`hold` keeps a pose; :meth:`from_reference` samples a trajectory."""

    def __init__(self, q, v, a, what: str):
        self.q, self.v, self.a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
        self.what = what
        self.steps = self.q.shape[0] - 1          # periods from the first sample to the last

    @classmethod
    def hold(cls, q0) -> "Target":
        q0 = np.asarray(q0, dtype=float)[None, :]
        z = np.zeros_like(q0)
        return cls(q0, z, z, "hold")

    @classmethod
    def from_reference(cls, reference, length: float, dt: float, what: str = "trajectory") -> "Target":
        q, v, a = reference.sample(np.arange(int(round(length / dt)) + 1) * dt)
        return cls(q, v, a, what)

    def at(self, k: int):
        k = min(k, self.q.shape[0] - 1)
        return self.q[k], self.v[k], self.a[k]

    def check(self, robot, q_arm, tolerance: float = START_TOLERANCE) -> None:
        """Refuse a target that starts away from the arm's pose or leaves the joint limits (before anything moves)."""
        names = robot.joint_names
        off = np.abs(self.q[0] - q_arm)
        if np.any(off > tolerance):
            j = int(np.argmax(off))
            raise ConfigError(self.what, "start", round(float(self.q[0, j]), 6),
                              f"a start within {tolerance:g} of the arm's pose: joint '{names[j]}' is at "
                              f"{q_arm[j]:.4f}, {off[j]:.4f} away (move the arm there first, or start the trajectory "
                              "at its pose)")
        lo, hi = robot.q_min, robot.q_max
        bad = (self.q < lo) | (self.q > hi)
        if bad.any():
            k, j = (int(x) for x in np.argwhere(bad)[0])
            raise ConfigError(self.what, "positions", round(float(self.q[k, j]), 6),
                              f"positions within joint '{names[j]}''s limits [{lo[j]:g}, {hi[j]:g}]")


@dataclass
class DriveLog:
    """What :func:`drive` recorded, one row per state the arm sent (m rows).

    Attributes:
        t: The robot's clock from the first state, s; t_start: the robot's clock at the first state. periods: Periods since the previous state (1, or more where
            the loop was late).
        q: Joint positions read. dq: The arm's measured velocities (``None`` if it sends none).
        tau: The joint torque that acted from the state to the next: what was sent, plus, for an arm that carries its
            own weight, the gravity torque its own model added.
        q_d, v_d: The target. q_hat, v_hat, tau_d_hat: The observer's estimate. flags: Fig. 5's flags.
        mode: The reaction's mode per state (0 tracking, 1 reacting, 2 returning, 3 held: nsmo.control.MODES).
        loop_s: The loop's own time per period: wall clock from the state's arrival to the command handed to the arm
            (the cycle, the arm's gravity torque, the limits). write_s: The arm's own ``write`` call per period
            (pylibfranka's ``writeOnce``: packing and sending the command).
        success_rate: The arm's command success rate (NaN where it reports none).
        stop_reason: Why the loop ended. address, joint_names, dt: The arm and its period.
        gains, protection: The observer gains and the ``ProtectionParams`` used. model: The model's name.
        compensates_gravity: Whether the arm carried its own weight (added its model's G(q) to what it was sent).
        startup_s: The observer's start-up, during which the flags were kept down (module docstring).
    """

    t: np.ndarray
    t_start: float
    periods: np.ndarray
    q: np.ndarray
    dq: np.ndarray | None
    tau: np.ndarray
    q_d: np.ndarray
    v_d: np.ndarray
    q_hat: np.ndarray
    v_hat: np.ndarray
    tau_d_hat: np.ndarray
    flags: np.ndarray
    mode: np.ndarray
    loop_s: np.ndarray
    write_s: np.ndarray
    success_rate: np.ndarray
    stop_reason: str
    address: str
    joint_names: tuple
    dt: float
    gains: object
    protection: ProtectionParams
    model: str
    compensates_gravity: bool
    startup_s: float = 0.0


#: Why a session ends when a reaction asks for the brakes (stop categories 0 and 1): the arm's own controller holds.
BRAKE_REASON = "brakes requested: the session ends and the arm's own controller holds it"


class _Stop:
    """Ctrl-C and SIGTERM set a flag the loop reads once per period (no exception inside a period)."""

    def __init__(self):
        self.reason = None
        self._old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                self._old[sig] = signal.signal(sig, self._handler)
            except ValueError:           # not the main thread: the caller handles its own signals
                pass
        return self

    def _handler(self, signum, frame):
        self.reason = f"signal {signal.Signals(signum).name}"

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)


def _records(m: int, n: int) -> dict:
    z = {k: np.zeros((m, n)) for k in ("q", "dq", "tau", "q_d", "v_d", "q_hat", "v_hat", "tau_d_hat")}
    z.update(t=np.zeros(m), periods=np.ones(m, dtype=np.int64), flags=np.zeros((m, n), dtype=bool),
             mode=np.zeros(m, dtype=np.int8), loop_s=np.zeros(m), write_s=np.zeros(m),
             success_rate=np.full(m, np.nan))
    return z


def _check(arm, robot, duration: float) -> float:
    if tuple(arm.joint_names) != tuple(robot.joint_names):
        raise ConfigError(arm.address, "joints", list(arm.joint_names),
                          f"the joints of the model '{robot.name}', {list(robot.joint_names)}")
    try:
        d = float(duration)
    except (TypeError, ValueError):
        d = float("nan")
    if not (np.isfinite(d) and arm.dt <= d <= MAX_DURATION):
        raise ConfigError("argument", "duration", duration, f"a duration from one period ({arm.dt:g} s) to "
                                                            f"{MAX_DURATION:g} s")
    return d


def drive(arm, robot, *, target=None, duration: float, protection: ProtectionParams | None = None,
          observer_gains=None, controller_gains=None, bandwidth: float | None = None,
          encoder_resolution: float | None = None, poles=(-40.0, -80.0), progress=None) -> DriveLog:
    """Drive ``arm`` with the protected cycle for ``duration`` s (module docstring).

    Args:
        arm: An :class:`~nsmo.live.interface.Arm`.
        robot: The model (:class:`nsmo.Robot`; an identified one, ideally), with the arm's joints.
        target: A :class:`Target`, or ``None`` to hold the pose the arm is in.
        duration: Seconds on the robot's clock.
        protection: Thresholds and reaction (default: ``ProtectionParams(n, strategy=1)``, torque bounds).
        observer_gains, controller_gains: Default: the recommended designs for the arm's period, the controller's with
            ``poles`` (rad/s; stiffer than the simulation's default −20, −40, so that a load the model lacks costs
            millimetres; docs/live.md).
        bandwidth, encoder_resolution: For the default observer design (default resolution: the arm's).
        progress: Called with the fraction done about a hundred times.

    Raises:
        ConfigError: Joints not the arm's, a bad duration, a target away from the arm's pose or outside the
            limits, Strategy 2 with ``phi_p = "geometry"`` (no simulator to give it) — before the arm moves.
        ArmError: The arm cannot be reached (before it moves).
    """
    duration = _check(arm, robot, duration)
    n, dt = robot.n, arm.dt

    res = arm.encoder_resolution if encoder_resolution is None else encoder_resolution
    og = observer_gains or design_observer(robot, dt, bandwidth=bandwidth, encoder_resolution=res)
    cg = controller_gains or design_controller(robot, og, poles=np.asarray(poles, dtype=float))
    pp = protection if protection is not None else ProtectionParams(n=n, strategy=1)
    if pp.strategy == 2 and pp.geometric:
        raise ConfigError(arm.address, "phi_p", "geometry", "'isolated' or the obstacle's side per joint: a live arm "
                                                           "has no simulator to say where the obstacle is")
    limit = np.minimum(np.asarray(arm.torque_limit, dtype=float), np.where(np.isfinite(robot.tau_max), robot.tau_max,
                                                                           np.inf))
    rate = float(arm.torque_rate_limit)         # the cycle's own rate limit: its anti-windup, and smooth stops (#22)
    cycle = ControlCycle(robot, og, cg, pp, dt, torque_limit=limit,
                         torque_rate_limit=rate if np.isfinite(rate) else None)
    first = arm.connect()
    target = Target.hold(first.q) if target is None else target
    target.check(robot, first.q)
    m = int(round(duration / dt)) + 1
    R = _records(m, n)
    startup = max(STARTUP, 3.0 / og.bandwidth if np.isfinite(og.bandwidth) and og.bandwidth > 0 else 0.0)
    reason, k, t_start = _run(arm, cycle, target, R, m, limit, int(round(startup / dt)), progress)
    rows = slice(0, k)
    return DriveLog(**{key: val[rows] for key, val in R.items()}, t_start=t_start, stop_reason=reason, address=arm.address,
                    joint_names=tuple(robot.joint_names), dt=dt, gains=og, protection=pp, model=robot.name,
                    compensates_gravity=arm.compensates_gravity, startup_s=startup)


def _run(arm, cycle: ControlCycle, target: Target, R: dict, m: int, limit: np.ndarray, startup: int, progress):
    """The periods themselves; returns why they ended, how many rows were recorded and the robot's clock at the
    first state."""
    dt, n = arm.dt, cycle.n
    obs, est = cycle.observer, cycle.estimate
    rate = float(arm.torque_rate_limit) * dt
    sent, bias = np.zeros(n), np.zeros(n)
    compensated = bool(arm.compensates_gravity)
    lag = int(getattr(arm, "latency", 0))
    applied = np.zeros((lag + 1, n))                # what each of the last writes made act, by iteration mod lag + 1
    told = applied[0]                               # the torque that acted over the period that just ended
    t_rec, q_rec, tau_rec, per_rec, loop_rec, write_rec = (R[x] for x in ("t", "q", "tau", "periods", "loop_s",
                                                                          "write_s"))
    limit = np.ascontiguousarray(limit, dtype=float)
    tick = max(1, m // 100)
    k, reason, t0 = 0, "end of the target", float("nan")
    clock = time.perf_counter
    gc.collect()
    gc.disable()
    try:
        with _Stop() as stop:
            st: ArmState = arm.begin()
            t0, t_prev, y_prev = st.t, st.t, st.q
            if compensated:                             # before the first write acts, the arm's own weight torque
                applied[:] = arm.gravity()
            cycle.reset(u_prev=applied[0])              # the cycle's rate limit ramps from it, as the loop's does
            while True:
                w0 = clock()
                periods = max(1, int(round((st.t - t_prev) / dt))) if k else 1
                if k:                                       # the write of `lag` iterations before the last acted
                    told = applied[(k - 1 - lag) % (lag + 1)]
                if periods > 1 and obs.initialized:        # the time that passed: the held torque, readings between
                    for j in range(1, periods):
                        obs.advance(y_prev + (st.q - y_prev) * (j / periods), told)
                step = int(round((st.t - t0) / dt))
                q_d, v_d, a_d = target.at(step)
                u = cycle.step(st.q, q_d, v_d, a_d, u_applied=told if k else None)
                if k < startup:                             # the observer's own start-up: no flag, no reaction
                    cycle.protection.reset()
                if compensated:                             # the arm adds its G(q): send what it adds it to
                    bias[:] = arm.gravity()
                acted = applied[k % (lag + 1)]              # what this write makes act, `lag` periods from now
                _kernels.send(u, bias, sent, acted, limit, rate * periods)
                w1 = clock()
                arm.write(sent)
                w2 = clock()
                loop_rec[k], write_rec[k] = w1 - w0, w2 - w1
                # row k: the torque acting over [t_k, t_k+1), the write of `lag` iterations before (nsmo's log convention)
                t_rec[k], per_rec[k], q_rec[k], tau_rec[k] = st.t - t0, periods, st.q, applied[(k - lag) % (lag + 1)]
                R["q_d"][k], R["v_d"][k] = q_d, v_d
                R["q_hat"][k], R["v_hat"][k], R["tau_d_hat"][k] = est.q, est.v, est.tau_d
                if k >= startup:
                    R["flags"][k] = cycle.reference.flags
                    R["mode"][k] = MODE_CODES[cycle.reference.mode]
                if st.dq is not None:
                    R["dq"][k] = st.dq
                if st.success_rate is not None:
                    R["success_rate"][k] = st.success_rate
                k += 1
                if progress is not None and k % tick == 0:
                    progress(k / m)
                if cycle.sensor_fault.any():
                    j = int(np.argmax(cycle.sensor_fault))
                    reason = f"sensor fault on joint '{cycle.robot.joint_names[j]}' (readings rejected)"
                    break
                if cycle.brake:                             # stop category 0 or 1: the brakes are the arm's own
                    reason = f"{BRAKE_REASON} ({cycle.protection.p.strategy})"
                    break
                if stop.reason is not None:
                    reason = stop.reason
                    break
                if k >= m or step >= m - 1:                 # the duration on the robot's clock, or the records full
                    break
                t_prev, y_prev = st.t, st.q
                st = arm.read()
    except ArmError as exc:
        reason = f"the arm ended the session: {exc}"
    except NsmoError as exc:
        reason = f"stopped: {exc}"
    finally:
        arm.stop()
        gc.enable()
    return reason, k, t0
