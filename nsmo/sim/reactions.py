"""The reaction benchmark's cases (``benchmarks/reactions.py``): an arm moving at a set tool speed meets a wall
(clamping) or a ball (a transient impact), with the plant differing from the model.

Each case, on any robot:

1. **motion**: a quintic from a pose q₀ along a joint-space direction d over 2 s, scaled so that the end
   effector moves at ``speed`` m/s at its peak (mid-way, t = 1 s, where the obstacle is), then held;
2. **plant**: the model's rotational inertias 10 % higher, and rotor inertia (0.05 kg m²) and Coulomb friction (0.5 N m)
   per joint beyond the model's — not its masses, so that the gravity model stays right (what float needs);
3. **thresholds**: τ_s,i = 3 × the largest |τ̂_d,i| of the same motion without contact after 0.3 s (at least 2 % of
   the largest torque it takes), as ``nsmo.sim.sizing`` sets them; the Strategies' δ, k and k_s scale with them;
4. **event**: ``"clamp"``, a wall across the end effector's path 40 ms ahead of it at 0.96 s (10 kN/m, as the
   issue's clamping case), standing to the end; or ``"ball"``, a 0.5 kg ball (0.1 kg on an arm under 5 kg) hitting
   a middle link head-on at 1 m/s against its motion at 1 s;
5. **stop2's hold**: the robot's :data:`HOLD_POLES` where it has them and its drives no torque-rate limit.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ConfigError

__all__ = ["EVENTS", "HOLD_POLES", "reaction_case", "case_thresholds"]

EVENTS = ("clamp", "ball")
#: The motion's start pose and joint-space direction per bundled robot (others: mid-range, joints 2 and 3).
_MOTION = {"paper_2dof": ([0.3, 0.5], [1.0, 0.5]),
           "ur5": ([0.0, -1.2, 1.2, -1.5, -1.5, 0.0], [0.0, 1.0, -0.5, 0.0, 0.0, 0.0]),
           "panda": ([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8], [0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0])}
_T, _DUR = 2.0, 2.5          # the quintic's duration and the run's, s
_ARMATURE, _COULOMB = 0.05, 0.5      # the rotor inertia (kg m²) and Coulomb friction (N m) the plant has beyond the model
#: stop2's hold per robot (``hold_poles``; others: the controller's poles, −40 and −80) on drives with no torque-rate
#: limit: the UR5's stiff enough that its pose is at rest within 50 ms of the flag at both speeds (the ball still
#: presses on the held arm after the stop); the others keep the controller's (with this hold the Panda comes to rest
#: against the clamp only after 0.4 s), and so does every arm behind a rate limit (at 1000 N m/s the UR5 held this
#: stiffly diverges after the ball). ``python benchmarks/stop2_hold.py`` measures the choice.
HOLD_POLES = {"ur5": (-160.0, -320.0)}


def _motion(robot, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """(q₀, q₁): the quintic's ends, scaled for the tool speed at mid-way."""
    if robot.name in _MOTION:
        q0, d = (np.array(x, dtype=float) for x in _MOTION[robot.name])
    else:
        lo, hi = np.where(np.isfinite(robot.q_min), robot.q_min, -1.0), np.where(np.isfinite(robot.q_max),
                                                                                  robot.q_max, 1.0)
        q0, d = 0.5 * (lo + hi), np.zeros(robot.n)
        d[1:3] = 1.0
    data = robot.model.createData()
    fid = robot.model.getFrameId(robot.end_effector)
    scale = 0.0
    for _ in range(3):                                     # the peak is reached mid-way: the Jacobian there
        pin.computeJointJacobians(robot.model, data, q0 + 0.5 * scale * d)
        pin.updateFramePlacements(robot.model, data)
        J = pin.getFrameJacobian(robot.model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
        per_unit = float(np.linalg.norm(J @ d)) * 1.875 / _T       # the quintic's peak speed is 1.875 x its mean
        if per_unit <= 0:
            raise ConfigError("reaction case", "robot", robot.name, "an arm whose end effector moves along d")
        scale = speed / per_unit
    return q0, q0 + scale * d


def _doc(robot, q0, q1, events: list, protection: dict, rate=None) -> dict:
    extra = {} if rate is None else {"torque_rate_limit": rate}
    # [plant] armature and coulomb are the simulated arm's own (they replace the model's): the model's plus what it
    # lacks, so that an arm whose URDF sidecar has rotor inertia (the paper arm's) is not made lighter than its model
    plant = {"inertia_scale": 1.1, "armature": (robot.armature + _ARMATURE).tolist(),
             "coulomb": (robot.coulomb + _COULOMB).tolist()}
    return {**extra, "name": "reaction-case", "robot": robot.name, "dt": 0.001, "duration": _DUR, "substeps": 2,
            "q0": q0.tolist(), "encoder_counts": 1048576,
            "reference": {"kind": "waypoints", "times": [0.0, _T], "positions": [q0.tolist(), q1.tolist()]},
            "observer": {"preset": "recommended"}, "controller": {"poles": [-40.0, -80.0]},
            "plant": plant,
            "protection": protection, "events": events}


def _scenario(doc: dict):
    from .scenario import scenario_from_dict

    return scenario_from_dict(doc, f"reaction case ({doc['robot']})", Path.cwd())


@lru_cache(maxsize=32)
def _thresholds(robot_name: str, speed: float) -> tuple:
    from ..model import load_robot
    from .run import run_scenario

    robot = load_robot(robot_name)
    q0, q1 = _motion(robot, speed)
    log = run_scenario(_scenario(_doc(robot, q0, q1, [], {"strategy": 0})), protected=False)
    late = log.signals["t"] >= 0.3
    noise = np.abs(log.signals["tau_d_hat"][late]).max(axis=0)
    floor = 0.02 * np.abs(log.signals["u"][late]).max(axis=0)
    return tuple(np.round(np.maximum.reduce([3.0 * noise, floor, np.full(robot.n, 1e-3)]), 4).tolist())


def case_thresholds(robot_name: str, speed: float) -> np.ndarray:
    """τ_s of the case (module docstring, step 3), computed once per robot and speed."""
    return np.array(_thresholds(robot_name, float(speed)))


def reaction_case(robot_name: str, event: str, speed: float, strategy, *, torque_rate_limit=None, **protection):
    """The :class:`~nsmo.sim.scenario.Scenario` of one case: ``event`` one of :data:`EVENTS`, the tool's peak
    ``speed`` in m/s, and the reaction (``strategy`` as :class:`~nsmo.detect.ProtectionParams` takes it; other
    ``[protection]`` keys in ``protection``, e.g. ``stop_decel=40.0``); ``torque_rate_limit`` (N m/s) for drives
    that limit it (default: none, and the thresholds are always those of the unlimited drives)."""
    from ..model import load_robot

    if event not in EVENTS:
        raise ConfigError("reaction case", "event", event, " or ".join(f"'{e}'" for e in EVENTS))
    if not (isinstance(speed, (int, float)) and np.isfinite(speed) and speed > 0):
        raise ConfigError("reaction case", "speed", speed, "a positive tool speed in m/s")
    robot = load_robot(robot_name)
    q0, q1 = _motion(robot, speed)
    tau_s = case_thresholds(robot_name, speed)
    protection = {"strategy": strategy, "tau_s": tau_s.tolist(), "delta": np.round(3.3 * tau_s, 4).tolist(),
                  "k": np.round(0.3 / tau_s, 4).tolist(), "k_s": np.round(0.9 / tau_s, 4).tolist(), **protection}
    if strategy == "stop2" and robot_name in HOLD_POLES and torque_rate_limit is None:
        protection.setdefault("hold_poles", list(HOLD_POLES[robot_name]))
    if event == "clamp":
        ev = {"name": "wall", "kind": "wall", "start": _T / 2 - 0.04, "gap": round(0.04 * speed, 6),
              "stiffness": 10_000.0}
    else:
        ev = _ball(robot, q0, q1)
    return _scenario(_doc(robot, q0, q1, [ev], protection, torque_rate_limit))


def _ball(robot, q0, q1) -> dict:
    """A ball at a middle link head-on, against the velocity its aim point has at 1 s."""
    from ..model.surface import link_segment
    from .scenario import resolve_frame

    frame = resolve_frame(robot, "@link:mid", "reaction case", "frame")
    a, b = link_segment(robot, frame)
    aim = a + 0.8 * (b - a)
    ref = _scenario(_doc(robot, q0, q1, [], {"strategy": 0})).reference
    q, v, _ = ref(_T / 2)
    data = robot.model.createData()
    fid = robot.model.getFrameId(frame)
    pin.computeJointJacobians(robot.model, data, q)
    pin.updateFramePlacements(robot.model, data)
    J6 = pin.getFrameJacobian(robot.model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    R = data.oMf[fid].rotation
    r = R @ aim
    pdot = J6[:3] @ v - np.cross(r, J6[3:] @ v)
    direction = -(R.T @ pdot) / max(float(np.linalg.norm(pdot)), 1e-9)        # head-on, in the link's frame
    mass = 0.5 if pin.computeTotalMass(robot.model) >= 5.0 else 0.1
    return {"name": "ball", "kind": "ball", "start": _T / 2 - 0.01, "frame": frame, "direction": direction.tolist(),
            "speed": 1.0, "mass": mass, "radius": 0.04, "link_radius": 0.04, "stiffness": 3000.0}
