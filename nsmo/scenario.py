"""Scenario files: a run described in TOML (robot, reference, gains, protection, events).

A scenario is a TOML file; bundled ones are found by name (``nsmo run paper-2dof``).
Every key is checked: an unknown key, a wrong type, an unknown robot or a
negative stiffness raises :class:`nsmo.ConfigError` naming the file, the key, the
value and what was expected. The keys are documented in ``docs/scenarios.md``.

Frame names in events may be a frame of the robot or a placeholder that works on
any robot: ``"@end_effector"``, ``"@link:K"`` (the link moved by joint K, counted from 0;
negative counts from the end) or ``"@link:mid"``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError, UnknownNameError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Scenario", "bundled_scenarios", "load_scenario", "Reference"]

_TOP = {"name", "description", "robot", "dt", "duration", "substeps", "encoder_counts", "q0",
        "reference", "observer", "controller", "protection", "friction", "events"}
_REFERENCE = {"kind", "amplitude", "omega", "phase", "offset", "times", "positions"}
_OBSERVER = {"preset", "bandwidth", "phi_ratio", "f_M", "f_m", "zeta", "switching", "boundary_layer", "substeps"}
_CONTROLLER = {"preset", "poles", "rho", "switching", "boundary_layer", "injection"}
_PROTECTION = {"strategy", "tau_s", "delta", "k", "k_s", "delta_t", "debounce", "hysteresis", "hold", "bounds",
               "return_time", "v_zero", "phi_p"}
_FRICTION = {"coulomb", "static", "v_eps", "stick_velocity", "stick_time"}
_EVENT = {
    "rope": {"name", "kind", "start", "end", "frame", "offset", "anchor", "length", "stiffness", "damping", "pull",
             "rise"},
    "ball": {"name", "kind", "start", "frame", "segment", "at", "direction", "speed", "mass", "radius",
             "link_radius", "gap", "stiffness", "damping"},
    "torque": {"name", "kind", "start", "end", "torque", "shape"},
}


def bundled_dir() -> Path:
    return Path(str(resources.files("nsmo") / "scenarios"))


def bundled_scenarios() -> dict[str, Path]:
    """Bundled scenario names and files."""
    return {p.stem: p for p in sorted(bundled_dir().glob("*.toml"))}


class _Reader:
    """Typed access to one table of a scenario file, with errors that name file and key."""

    def __init__(self, src: Any, table: dict, prefix: str, allowed: set[str]):
        self.src, self.t, self.prefix = src, table, prefix
        if not isinstance(table, dict):
            raise ConfigError(src, prefix.rstrip("."), table, "a table")
        for key in table:
            if key not in allowed:
                raise ConfigError(src, prefix + key, table[key], "one of the keys " + ", ".join(sorted(allowed)))

    def key(self, k: str) -> str:
        return self.prefix + k

    def has(self, k: str) -> bool:
        return k in self.t

    def number(self, k, default=None, *, positive=False, nonneg=False, integer=False):
        if k not in self.t:
            if default is None:
                raise ConfigError(self.src, self.key(k), None, "a value (missing key)")
            return default
        v = self.t[k]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
        if integer:
            ok = ok and float(v).is_integer()
        if not ok or (positive and v <= 0) or (nonneg and v < 0):
            what = "an integer" if integer else "a number"
            what = f"a positive {what[2:]}" if positive else f"a non-negative {what[2:]}" if nonneg else what
            raise ConfigError(self.src, self.key(k), v, what)
        return int(v) if integer else float(v)

    def string(self, k, default=None, choices=None):
        if k not in self.t:
            if default is None:
                raise ConfigError(self.src, self.key(k), None, "a string (missing key)")
            return default
        v = self.t[k]
        if not isinstance(v, str) or (choices is not None and v not in choices):
            raise ConfigError(self.src, self.key(k), v, "one of " + ", ".join(repr(c) for c in choices) if choices else "a string")
        return v

    def vector(self, k, n=None, default=None, *, nonneg=False, length=None):
        """A number (broadcast to n) or a list of numbers."""
        if k not in self.t:
            return default
        v = self.t[k]
        expect = f"a number or a list of {n or length} numbers" + (" (non-negative)" if nonneg else "")
        if isinstance(v, bool):
            raise ConfigError(self.src, self.key(k), v, expect)
        if isinstance(v, (int, float)):
            if length is not None:
                raise ConfigError(self.src, self.key(k), v, f"a list of {length} numbers")
            arr = np.full(n, float(v))
        elif isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            arr = np.array(v, dtype=float)
            want = length if length is not None else n
            if want is not None and arr.shape != (want,):
                raise ConfigError(self.src, self.key(k), v, expect)
        else:
            raise ConfigError(self.src, self.key(k), v, expect)
        if not np.isfinite(arr).all() or (nonneg and np.any(arr < 0)):
            raise ConfigError(self.src, self.key(k), v, expect)
        return arr


@dataclass
class Reference:
    """The nominal reference trajectory q_d(t) with its derivatives.

    ``sinusoid``: q_d = offset + amplitude · sin(omega · t + phase) per joint (the paper's
    Section IV reference). ``waypoints``: quintic segments with zero velocity and
    acceleration at each waypoint.
    """

    kind: str
    amplitude: np.ndarray | None = None
    omega: np.ndarray | None = None
    phase: np.ndarray | None = None
    offset: np.ndarray | None = None
    times: np.ndarray | None = None
    positions: np.ndarray | None = None

    def __call__(self, t: float):
        """q_d, q̇_d, q̈_d at time t."""
        q, v, a = self.sample(np.array([float(t)]))
        return q[0], v[0], a[0]

    def sample(self, t: np.ndarray):
        """q_d, q̇_d, q̈_d at the times t (shape (m,)), each of shape (m, n): a whole run at once."""
        t = np.asarray(t, dtype=float)[:, None]
        if self.kind == "sinusoid":
            arg = self.omega * t + self.phase
            s, c = np.sin(arg), np.cos(arg)
            return (self.offset + self.amplitude * s, self.amplitude * self.omega * c,
                    -self.amplitude * self.omega**2 * s)
        T, P = self.times, self.positions
        i = np.clip(np.searchsorted(T, t[:, 0], side="right") - 1, 0, len(T) - 2)
        h = (T[i + 1] - T[i])[:, None]
        s = np.clip((t - T[i][:, None]) / h, 0.0, 1.0)    # held at the first and last waypoint
        d = P[i + 1] - P[i]
        b = 10 * s**3 - 15 * s**4 + 6 * s**5
        db = (30 * s**2 - 60 * s**3 + 30 * s**4) / h
        ddb = (60 * s - 180 * s**2 + 120 * s**3) / h**2
        return P[i] + d * b, d * db, d * ddb


@dataclass
class Scenario:
    """A parsed, validated scenario (see :func:`load_scenario`)."""

    name: str
    source: str
    robot_name: str
    robot: Any
    dt: float
    duration: float
    substeps: int
    encoder_counts: float | None
    reference: Reference
    q0: np.ndarray
    observer: Any
    controller: Any
    protection: dict
    friction: dict | None
    events: list = field(default_factory=list)
    description: str = ""


def _resolve_frame(robot, name: str, src, key: str) -> str:
    if name == "@end_effector":
        return robot.end_effector
    if name.startswith("@link:"):
        links = robot.link_names
        tag = name[len("@link:"):]
        try:
            idx = len(links) // 2 if tag == "mid" else int(tag)
            return links[idx]
        except (ValueError, IndexError):
            raise ConfigError(src, key, name, f"'@link:K' with K in [-{len(links)}, {len(links) - 1}] or '@link:mid'") from None
    if not robot.model.existFrame(name):
        raise UnknownNameError("frame", f"{name}' in {src}: '{key}", [f.name for f in robot.model.frames])
    return name


def _default_segment(robot, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """The link capsule's axis: from the frame's origin to its child joint's origin (or the next frame on it)."""
    model = robot.model
    fid = model.getFrameId(frame)
    jid = model.frames[fid].parentJoint
    fMj = model.frames[fid].placement.inverse()
    children = [j for j in range(1, model.njoints) if model.parents[j] == jid]
    if children:
        end = fMj.act(model.jointPlacements[children[0]].translation)
    else:
        on_joint = [f for f in model.frames if f.parentJoint == jid and np.linalg.norm(f.placement.translation) > 1e-6]
        end = fMj.act(on_joint[-1].placement.translation) if on_joint else np.array([0.1, 0.0, 0.0])
    return fMj.act(np.zeros(3)), end


def load_scenario(name_or_path: str | Path, *, robot: str | None = None) -> Scenario:
    """Read and validate a scenario file (a bundled name or a path).

    Args:
        name_or_path: ``"paper-2dof"`` (see ``bundled_scenarios()``) or a TOML path.
        robot: Run the scenario on another robot (catalog name or URDF path) than its own.

    Raises:
        ConfigError, UnknownNameError, UrdfError: With the file, key and value.
    """
    from .design import ControllerGains, ObserverGains, design_controller, design_observer
    from .robots import load_robot

    bundled = bundled_scenarios()
    path = bundled.get(str(name_or_path), Path(name_or_path))
    if not path.is_file():
        raise UnknownNameError("scenario", str(name_or_path), list(bundled) + ["<path to a .toml file>"])
    src = str(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(src, "<file>", path.name, f"valid TOML ({exc})") from None
    top = _Reader(src, data, "", _TOP)
    robot_name = robot or top.string("robot")
    try:
        rb = load_robot(robot_name)
    except UnknownNameError as exc:
        raise ConfigError(src, "robot", robot_name, f"a robot name from `nsmo robots` or a URDF path ({exc})") from None
    n = rb.n
    dt = top.number("dt", 1e-3, positive=True)
    duration = top.number("duration", positive=True)
    substeps = top.number("substeps", 10, positive=True, integer=True)
    counts = top.number("encoder_counts", 2.0**16, positive=True) if top.has("encoder_counts") else 2.0**16

    # Reference
    rr = _Reader(src, data.get("reference", {"kind": "sinusoid"}), "reference.", _REFERENCE)
    kind = rr.string("kind", "sinusoid", ("sinusoid", "waypoints"))
    if kind == "sinusoid":
        ref = Reference("sinusoid", amplitude=rr.vector("amplitude", n, np.zeros(n)),
                        omega=rr.vector("omega", n, np.ones(n)), phase=rr.vector("phase", n, np.zeros(n)),
                        offset=rr.vector("offset", n, rb.neutral()))
    else:
        times = rr.vector("times", None)
        pos = rr.t.get("positions")
        if times is None or len(times) < 2 or np.any(np.diff(times) <= 0):
            raise ConfigError(src, "reference.times", rr.t.get("times"), "at least 2 increasing times (s)")
        try:
            P = np.array(pos, dtype=float)
        except (TypeError, ValueError):
            P = None
        if P is None or P.shape != (len(times), n) or not np.isfinite(P).all():
            raise ConfigError(src, "reference.positions", pos, f"{len(times)} lists of {n} joint positions")
        ref = Reference("waypoints", times=times, positions=P)
    q0 = top.vector("q0", n, None)
    if q0 is None:
        q0 = ref(0.0)[0]

    # Observer and controller
    orr = _Reader(src, data.get("observer", {}), "observer.", _OBSERVER)
    preset = orr.string("preset", "recommended", ("recommended", "paper"))
    if preset == "paper":
        og = ObserverGains.paper(n, switching=orr.string("switching", "sign", ("sign", "sat", "tanh")),
                                 boundary_layer=orr.number("boundary_layer", 5e-5, positive=True),
                                 substeps=orr.number("substeps", 1, positive=True, integer=True))
    else:
        og = design_observer(
            rb, dt, bandwidth=orr.number("bandwidth", 0.0, positive=True) if orr.has("bandwidth") else None,
            phi_ratio=orr.number("phi_ratio", 0.002, positive=True), f_M=orr.number("f_M", 20.0, nonneg=True),
            f_m=orr.number("f_m", 100.0, nonneg=True), zeta=orr.number("zeta", 0.1, nonneg=True),
            switching=orr.string("switching", "sat", ("sign", "sat", "tanh")),
            boundary_layer=orr.number("boundary_layer", 1.0, positive=True) if orr.has("boundary_layer") else None,
            substeps=orr.number("substeps", 1, positive=True, integer=True),
            encoder_resolution=2 * np.pi / counts)
    cr = _Reader(src, data.get("controller", {}), "controller.", _CONTROLLER)
    cpreset = cr.string("preset", "recommended", ("recommended", "paper"))
    sw = cr.string("switching", "sat", ("sign", "sat", "tanh"))
    bl = cr.number("boundary_layer", 0.05, positive=True)
    inj = cr.string("injection", "none" if cpreset == "recommended" else "printed", ("printed", "effective", "none"))
    if cpreset == "paper":
        if n != 2:
            raise ConfigError(src, "controller.preset", "paper", "'recommended' (the paper's K is for 2 joints)")
        cg = ControllerGains.paper(og, switching=sw, boundary_layer=bl, injection=inj,
                                   rho=cr.number("rho", 0.0, nonneg=True) if cr.has("rho") else None)
    else:
        poles = cr.vector("poles", None, np.array([-20.0, -40.0]), length=2)
        if np.any(poles >= 0):
            raise ConfigError(src, "controller.poles", poles.tolist(), "two negative poles (rad/s)")
        cg = design_controller(rb, og, poles=poles, rho=cr.vector("rho", n, np.full(n, 0.5), nonneg=True),
                               switching=sw, boundary_layer=bl, injection=inj)

    # Protection (validated again by ProtectionParams)
    pr = _Reader(src, data.get("protection", {}), "protection.", _PROTECTION)
    prot: dict[str, Any] = {}
    for k in ("tau_s", "delta", "k", "k_s"):
        if pr.has(k):
            prot[k] = pr.vector(k, n, nonneg=True)
    if pr.has("strategy"):
        prot["strategy"] = pr.number("strategy", integer=True)
        if prot["strategy"] not in (0, 1, 2):
            raise ConfigError(src, "protection.strategy", prot["strategy"], "0, 1 or 2")
    for k in ("delta_t", "debounce", "hysteresis", "hold", "return_time", "v_zero"):
        if pr.has(k):
            prot[k] = pr.number(k, nonneg=True)
    if pr.has("bounds"):
        prot["bounds"] = pr.string("bounds", choices=("any", "flagged", "always"))
    if pr.has("phi_p"):
        if pr.t["phi_p"] == "geometry":
            prot["phi_p"] = "geometry"
        else:
            try:
                prot["phi_p"] = pr.vector("phi_p", n)
            except ConfigError:
                raise ConfigError(src, "protection.phi_p", pr.t["phi_p"],
                                  f"'geometry' or the obstacle side per joint (a number or {n} numbers)") from None
    if "hysteresis" in prot and not prot["hysteresis"] < 1:
        raise ConfigError(src, "protection.hysteresis", prot["hysteresis"], "a fraction in [0, 1)")

    fric = None
    if "friction" in data:
        fr = _Reader(src, data["friction"], "friction.", _FRICTION)
        fric = {"coulomb": fr.vector("coulomb", n, np.zeros(n), nonneg=True),
                "static": fr.vector("static", n, np.zeros(n), nonneg=True)}
        for k in ("v_eps", "stick_velocity", "stick_time"):
            if fr.has(k):
                fric[k] = fr.number(k, positive=True)

    events = []
    raw = data.get("events", [])
    if not isinstance(raw, list):
        raise ConfigError(src, "events", raw, "an array of tables [[events]]")
    names = set()
    for i, ev in enumerate(raw):
        if not isinstance(ev, dict):
            raise ConfigError(src, f"events[{i}]", ev, "a table")
        kind = ev.get("kind")
        if kind not in _EVENT:
            raise ConfigError(src, f"events[{i}].kind", kind, "'rope', 'ball' or 'torque'")
        er = _Reader(src, ev, f"events[{i}].", _EVENT[kind])
        name = er.string("name", f"{kind}{i + 1}")
        if name in names:
            raise ConfigError(src, f"events[{i}].name", name, "a name not used by another event")
        names.add(name)
        start = er.number("start", nonneg=True)
        if kind == "torque":
            end = er.number("end", positive=True)
            if end <= start:
                raise ConfigError(src, f"events[{i}].end", end, f"a time after start = {start}")
            events.append(dict(kind=kind, name=name, start=start, end=end, torque=er.vector("torque", n, length=None),
                               shape=er.string("shape", "constant", ("constant", "pulse", "ramp"))))
            if events[-1]["torque"] is None:
                raise ConfigError(src, f"events[{i}].torque", None, f"{n} joint torques (missing key)")
            continue
        frame = _resolve_frame(rb, er.string("frame", "@end_effector" if kind == "rope" else "@link:mid"), src,
                               f"events[{i}].frame")
        stiff = er.number("stiffness", 200.0 if kind == "rope" else 2000.0, nonneg=True)
        damp = er.number("damping", 2.0 if kind == "rope" else 1.0, nonneg=True)
        if kind == "rope":
            end = er.number("end", positive=True)
            if end <= start:
                raise ConfigError(src, f"events[{i}].end", end, f"a time after start = {start}")
            anchor = er.vector("anchor", None, None, length=3)
            events.append(dict(kind=kind, name=name, start=start, end=end, frame=frame, stiffness=stiff, damping=damp,
                               length=er.number("length", 0.3, positive=True), anchor=anchor,
                               pull=er.number("pull", 0.0, nonneg=True), rise=er.number("rise", 0.05, nonneg=True),
                               offset=er.vector("offset", None, np.zeros(3), length=3)))
        else:
            seg = ev.get("segment")
            if seg is None:
                seg = _default_segment(rb, frame)
            else:
                try:
                    seg = tuple(np.array(s_, dtype=float).reshape(3) for s_ in seg)
                    assert len(seg) == 2
                except (TypeError, ValueError, AssertionError):
                    raise ConfigError(src, f"events[{i}].segment", ev.get("segment"), "two 3-vectors [[x,y,z],[x,y,z]]") from None
            direction = er.vector("direction", None, None, length=3)
            if direction is None or np.linalg.norm(direction) == 0:
                raise ConfigError(src, f"events[{i}].direction", ev.get("direction"), "a non-zero 3-vector (missing key)")
            at = er.number("at", 0.8, nonneg=True)
            if at > 1:
                raise ConfigError(src, f"events[{i}].at", at, "a fraction in [0, 1] along the link")
            events.append(dict(kind=kind, name=name, start=start, frame=frame, segment=seg, at=at, direction=direction,
                               speed=er.number("speed", 1.0, positive=True), mass=er.number("mass", 0.5, positive=True),
                               radius=er.number("radius", 0.04, positive=True),
                               link_radius=er.number("link_radius", 0.02, nonneg=True),
                               gap=er.number("gap", 0.005, nonneg=True), stiffness=stiff, damping=damp))
    for e in events:
        if e["start"] >= duration:
            raise ConfigError(src, f"event '{e['name']}'.start", e["start"], f"a time before duration = {duration}")
    return Scenario(name=top.string("name", path.stem), source=src, robot_name=robot_name, robot=rb, dt=dt,
                    duration=duration, substeps=substeps, encoder_counts=counts, reference=ref, q0=q0, observer=og,
                    controller=cg, protection=prot, friction=fric, events=events,
                    description=top.string("description", ""))
