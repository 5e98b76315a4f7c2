"""A starter scenario sized to any robot (``nsmo new-scenario``; ``nsmo run generic-rope-ball --robot NAME``).

A scenario written for one arm fits no other: thresholds of 3 N m detect nothing on an arm whose largest
gravity torque is 0.46 N m, and a rope that tugs a UR5 gently drags a small arm off its path. The sizing
follows the rule the paper's scenario follows (its events peak at 2.8–3.8 times τ_s):

1. **reference**: sinusoids of 0.2 rad (or a quarter of the joint's range, m for a prismatic joint) at
   0.8 rad/s about a pose inside the limits (the default offset of a sinusoid reference);
2. **thresholds**: the observer is run on a 4 s contact-free simulation of that motion, and
   τ_s,i = 3 × the largest |τ̂_d,i| after the first second (the reaction and the return move faster than the
   task, and the observer reads more there), at least 2 % of the largest torque the motion
   takes on that joint; the reaction's δ, k and k_s scale with τ_s (δ = 3.3 τ_s, k = 0.3/τ_s,
   k_s = 0.9/τ_s: the generic scenario's values at τ_s = 3 N m);
3. **events**: a rope on the end effector at 2 s (on the link before it if that throws a light last joint,
   e.g. an unlocked gripper) and a ball on a middle link at 5 s, flying across the link along the axis that
   loads the joints most; both start from the generic scenario's events scaled by τ_s / 3 N m and are each
   simulated alone without protection and rescaled (the rope's stiffness and damping by the ratio; the ball's
   speed by its 5/12 and its mass by its 5/6 power, so a Hertz contact's peak force scales by the ratio)
   until the observer's peak |τ̂_d| over each is 1.8–3.5 times τ_s (target 2.5): what the flag sees. The
   true peak joint torque is reported too (higher for a contact shorter than the observer's response).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from .._toml import dumps
from ..errors import NsmoError

__all__ = ["TARGET_RATIO", "scenario_file_name", "size_scenario", "starter_scenario_toml"]

#: The observer's peak |τ̂_d| over each event, in units of τ_s, the sizing aims at (accepting 1.8–3.5).
TARGET_RATIO = 2.5
_ACCEPT = (1.8, 3.5)


def _doc(robot_key: str, robot, duration: float, dt: float) -> dict:
    rng = robot.q_max - robot.q_min
    amp = np.where(np.isfinite(rng), np.minimum(0.2, 0.25 * rng), 0.2)
    return {
        "name": f"starter-{robot.name}", "robot": robot_key, "dt": dt, "duration": duration, "substeps": 2,
        "description": f"starter scenario sized to {robot.name} (nsmo new-scenario): rope on the end effector "
                       "at 2 s, ball on a middle link at 5 s",
        "reference": {"kind": "sinusoid", "amplitude": amp, "omega": 0.8},
        "observer": {"preset": "recommended"},
        "protection": {"strategy": 2, "phi_p": "geometry"},
        "events": [],
    }


def _load(doc: dict):
    from .scenario import load_scenario

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "sizing.toml"
        p.write_text(dumps(doc))
        return load_scenario(p)


def _peak_ratios(log, tau_s: np.ndarray) -> list[float]:
    """Per event, the largest |τ̂_d,i| / τ_s,i the observer reads while its force acts and 0.1 s after (0 if it never
    acts): what decides whether the flag can rise (a contact shorter than the observer's response reads lower than
    its true peak)."""
    S = log.signals
    out = []
    for j in range(len(log.event_names)):
        on = np.flatnonzero(S["force"][:, j] > 0)
        if on.size == 0:
            out.append(0.0)
            continue
        win = slice(on[0], min(on[-1] + int(round(0.1 / log.signals["t"][1])), len(S["t"])))
        out.append(float((np.abs(S["tau_d_hat"][win]) / tau_s).max()))
    return out


def _true_ratios(log, tau_s: np.ndarray) -> list[float]:
    """Per event, the largest true |τ_d,i| / τ_s,i while its force acts."""
    S = log.signals
    return [float((np.abs(S["tau_env"][S["force"][:, j] > 0]) / tau_s).max()) if (S["force"][:, j] > 0).any() else 0.0
            for j in range(len(log.event_names))]


def _ball_direction(robot, sc, frame: str, tau_s: np.ndarray, t: float) -> list[float]:
    """The link-frame axis (±x, ±y, ±z) across the link along which a push at the ball's aim point loads the joints
    most, relative to τ_s, at the reference pose of time t (a push along a joint's own axis would load nothing)."""
    import pinocchio as pin

    from ..model.robot import frame_index
    from ..model.surface import link_segment
    from .scenario import resolve_frame

    name = resolve_frame(robot, frame, "sizing", "frame")
    a, b = link_segment(robot, name)
    q = sc.reference(t)[0]
    fid = frame_index(robot.model, name)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    R = data.oMf[fid].rotation
    point = a + 0.8 * (b - a)
    J6 = pin.computeFrameJacobian(robot.model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    r = R @ point
    J = J6[:3] - np.cross(r, J6[3:].T).T                  # the aim point's linear Jacobian (world)
    seg = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
    # across the link only: a ball launched along the capsule's axis would start inside it
    axes = [s * e for e in np.eye(3) for s in (1.0, -1.0) if abs(float(e @ seg)) < 0.5]
    load = [np.max(np.abs(J.T @ (R @ d)) / tau_s) for d in axes]
    return axes[int(np.argmax(load))].tolist()


def _size_one(doc: dict, event: dict, end: float, knob: str, tau_s, run_scenario) -> tuple[float | None, int]:
    """Rescale one event (in place) until its peak |τ̂_d| is within the accepted ratios; (ratio or None, tries).

    The strength ``x`` (the rope's stiffness, or the ball's momentum scale) moves by the ratio's error, kept inside
    the bracket of strengths already found too weak and too strong (then halved geometrically): a light arm that
    a strong event throws out of the plausible does not make it oscillate."""
    lo, hi, x = 0.0, np.inf, 1.0
    base = dict(event)
    for tries in range(1, 13):
        if knob == "stiffness":            # tension ∝ k for a given stretch
            event["stiffness"], event["damping"] = round(base["stiffness"] * x, 6), round(base["damping"] * x, 6)
        else:     # Hertz: peak force ∝ m^(3/5) v^(6/5); a ball the arm runs into pushes back ∝ m
            event["speed"], event["mass"] = round(base["speed"] * x ** (5 / 12), 6), round(base["mass"] * x ** (5 / 6), 6)
        try:
            r = _peak_ratios(run_scenario(_load(dict(doc, duration=end, events=[event])), protected=False), tau_s)[0]
        except NsmoError:                  # far too strong: the arm was thrown out of the plausible
            r = np.inf
        if _ACCEPT[0] <= r <= _ACCEPT[1]:
            return r, tries
        if r < _ACCEPT[0]:
            lo = max(lo, x)
        else:
            hi = min(hi, x)
        nxt = x * float(np.clip(TARGET_RATIO / max(r, 1e-3), 0.02, 50.0)) if np.isfinite(r) else x * 0.1
        if not lo < nxt < hi:
            nxt = np.sqrt(lo * hi) if lo > 0 and np.isfinite(hi) else nxt
        x = nxt
    return None, tries


def size_scenario(robot_name: str, *, duration: float = 7.0, dt: float = 1e-3, progress=None) -> tuple[dict, dict]:
    """The starter scenario for ``robot_name`` (a catalog name or URDF path), sized as the module docstring says.

    Returns:
        (scenario document for :func:`nsmo._toml.dumps`, report: thresholds, each event's peak ratio, iterations).

    Raises:
        NsmoError: The events could not be sized (e.g. the arm cannot feel them at its end effector).
    """
    from ..model import load_robot
    from .run import run_scenario

    robot = load_robot(robot_name)
    key = robot_name if not Path(robot_name).suffix else str(Path(robot_name).resolve())
    doc = _doc(key, robot, duration, dt)
    quiet = dict(doc, duration=4.0, protection={"strategy": 0})
    log = run_scenario(_load(quiet), protected=False)
    late = log.signals["t"] >= 1.0
    noise = np.abs(log.signals["tau_d_hat"][late]).max(axis=0)
    floor = 0.02 * np.abs(log.signals["u"][late]).max(axis=0)     # 2 % of the torque the motion takes
    tau_s = np.round(np.maximum.reduce([3.0 * noise, floor, np.full(robot.n, 1e-3)]), 4)
    doc["protection"] = {"strategy": 2, "tau_s": tau_s, "delta": np.round(3.3 * tau_s, 4),
                         "k": np.round(0.3 / tau_s, 4), "k_s": np.round(0.9 / tau_s, 4), "phi_p": "geometry"}
    scale = float(np.median(tau_s)) / 3.0              # the generic scenario's events suit τ_s = 3 N m (UR5)
    rope = {"name": "rope pull", "kind": "rope", "start": 2.0, "end": 2.4, "frame": "@end_effector", "length": 0.4,
            "pull": 0.02, "stiffness": round(600.0 * scale, 4), "damping": round(5.0 * scale, 4)}
    ball = {"name": "ball hit", "kind": "ball", "start": 5.0, "frame": "@link:mid",
            "direction": _ball_direction(robot, _load(quiet), "@link:mid", tau_s, 5.0),
            "speed": 0.8, "mass": round(float(np.clip(scale, 0.05, 1.0)), 4), "radius": 0.05, "link_radius": 0.06,
            "stiffness": 3000.0}
    ratios, tries = [], 0
    for event, end, knob in ((rope, 2.6, "stiffness"), (ball, min(duration, 5.5), "speed")):   # one at a time
        start = dict(event)
        # A rope on the end effector may only throw a light last joint (a gripper): then on the link before it.
        frames = ["@end_effector", "@link:-2"] if event is rope and robot.n > 2 else [event["frame"]]
        for frame in frames:
            event.update(start, frame=frame)
            r = _size_one(doc, event, end, knob, tau_s, run_scenario)
            tries += r[1]
            if r[0] is not None:
                break
        if r[0] is None:
            raise NsmoError(f"could not size the {event['name']} to {robot.name} (frames {frames}): its peak "
                            f"estimated torque stayed outside {_ACCEPT[0]}-{_ACCEPT[1]} times tau_s, or the arm was thrown out of "
                            "the plausible (lock a gripper in the robot's sidecar)")
        ratios.append(r[0])
        if progress is not None:
            progress(len(ratios) / 2)
    doc["events"] = [rope, ball]
    both = run_scenario(_load(dict(doc, duration=min(duration, 5.5))), protected=False)     # the two together
    names = ("rope pull", "ball hit")
    report = {"tau_s": tau_s.tolist(), "peak_ratio": dict(zip(names, _peak_ratios(both, tau_s))),
              "true_peak_ratio": dict(zip(names, _true_ratios(both, tau_s))), "iterations": tries, "robot": robot.name}
    return doc, report


def scenario_file_name(robot_name: str) -> str:
    """Where ``nsmo new-scenario`` writes by default: ``<stem>-scenario.toml`` (never ``<stem>.toml``, the name of
    a URDF's sidecar)."""
    return f"{Path(robot_name).stem if Path(robot_name).suffix else robot_name}-scenario.toml"


def starter_scenario_toml(doc: dict, report: dict, out_dir: str | Path | None = None) -> str:
    """The sized scenario as a commented TOML file; with ``out_dir`` (the folder it is written to), a URDF path
    relative to it, as scenario files hold them."""
    import os

    r = report
    if out_dir is not None and Path(doc["robot"]).suffix:
        doc = dict(doc, robot=Path(os.path.relpath(doc["robot"], Path(out_dir).resolve())).as_posix())
    head = (f"Starter scenario for {r['robot']}, written by nsmo new-scenario (nsmo.sim.sizing).\n"
            f"tau_s: 3 x the largest |tau_d_hat| on 4 s of contact-free motion (at least 2 % of the largest torque\n"
            f"the motion takes): {r['tau_s']} N m. Events sized so that the observer reads about {TARGET_RATIO} x tau_s:\n"
            + "".join(f"  {k}: estimate {v:.2f} x tau_s, true peak joint torque {r['true_peak_ratio'][k]:.2f} x tau_s\n"
                      for k, v in r["peak_ratio"].items())
            + "An nsmo scenario (not a robot sidecar). Keys: docs/scenarios.md. Run: nsmo run --scenario THIS_FILE")
    return dumps(doc, head)


def generic_scenario(robot_name: str, *, model=None, protection=None, progress=None, notify=None, strategy=None):
    """``generic-rope-ball`` sized to ``robot_name`` (:func:`size_scenario`: thresholds from its own contact-free
    estimate, events at about 2.5 times them), as a :class:`~nsmo.sim.scenario.Scenario` under the generic
    scenario's name; ``model``, ``protection`` and ``strategy`` as for :func:`~nsmo.sim.scenario.load_scenario`. ``notify``,
    if given, receives the report of the sizing (thresholds and each event's peak ratio)."""
    from pathlib import Path

    from .._toml import plain
    from .scenario import scenario_from_dict

    doc, rep = size_scenario(robot_name, progress=progress)
    doc.update(name="generic-rope-ball", description=f"generic-rope-ball sized to {rep['robot']} (nsmo.sim.sizing)")
    if notify is not None:
        notify(rep)
    # the document as a TOML file would hold it (lists, not arrays), without writing one
    return scenario_from_dict(plain(doc), "generic-rope-ball (sized)", Path.cwd(), model=model, protection=protection,
                              strategy=strategy)
