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

import dataclasses
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .._toml import Reader, load_toml
from ..design import ControllerGains, ObserverGains, design_controller, design_observer
from ..detect import ProtectionParams, check_thresholds
from ..errors import ConfigError, DesignError, UnknownNameError
from ..identify.excite import FourierTrajectory
from ..model import load_robot
from ..model.surface import link_segment
from .plant import MAX_SPLIT
from .environment import Ball, Push, Rope, TorqueEvent, Wall
from .reference import Reference, read_trajectory
from .truth import PLANT_KEYS, read_plant

__all__ = ["Scenario", "bundled_scenarios", "load_scenario", "scenario_from_dict", "scenario_toml"]

_TOP = {"name", "description", "robot", "dt", "duration", "substeps", "encoder_counts", "torque_rate_limit", "q0", "limits",
        "reference", "observer", "controller", "protection", "friction", "plant", "events"}
_REFERENCE = {"kind", "amplitude", "omega", "phase", "offset", "times", "positions", "file", "period", "a", "b"}
_OBSERVER = {"preset", "bandwidth", "phi_ratio", "f_M", "f_m", "zeta", "switching", "boundary_layer", "substeps"}
_CONTROLLER = {"preset", "poles", "rho", "switching", "boundary_layer", "injection"}
_FRICTION = {"coulomb", "static", "drag", "load", "v_eps", "stick_velocity", "stick_time", "stick", "stribeck_velocity"}
#: An event's keys in the order a resolved scenario writes them (as the reader builds them).
_EVENT_ORDER = {
    "torque": ("name", "start", "end", "torque", "shape"),
    "rope": ("name", "start", "end", "frame", "stiffness", "damping", "length", "anchor", "pull", "rise", "offset"),
    "ball": ("name", "start", "frame", "segment", "at", "direction", "speed", "mass", "radius", "link_radius", "gap",
             "stiffness", "damping"),
    "wall": ("name", "start", "end", "frame", "offset", "gap", "stiffness", "damping", "normal", "plane"),
    "push": ("name", "start", "end", "frame", "segment", "at", "direction", "force", "shape", "radius", "across"),
}
_EVENT = {
    "rope": {"name", "kind", "start", "end", "frame", "offset", "anchor", "length", "stiffness", "damping", "pull",
             "rise"},
    "ball": {"name", "kind", "start", "frame", "segment", "at", "direction", "speed", "mass", "radius",
             "link_radius", "gap", "stiffness", "damping"},
    "torque": {"name", "kind", "start", "end", "torque", "shape"},
    "wall": {"name", "kind", "start", "end", "frame", "offset", "gap", "stiffness", "damping", "normal", "plane"},
    "push": {"name", "kind", "start", "end", "frame", "segment", "at", "direction", "force", "shape", "radius",
             "across"},
}


def bundled_dir() -> Path:
    return Path(str(resources.files("nsmo.sim") / "scenarios"))


def bundled_scenarios() -> dict[str, Path]:
    """Bundled scenario names and files."""
    return {p.stem: p for p in sorted(bundled_dir().glob("*.toml"))}


@dataclass(frozen=True)
class Scenario:
    """A parsed, validated scenario (see :func:`load_scenario`): a frozen record of typed parts — the model and the
    simulated arm (:class:`nsmo.Robot`), the :class:`~nsmo.sim.reference.Reference`, the gains, the
    :class:`~nsmo.ProtectionParams`, the events (:class:`~nsmo.sim.environment.Rope`, ``Ball``, ``TorqueEvent``; a run
    works on copies) — from which a run is built (:func:`nsmo.sim.run_scenario`). :meth:`replace` makes a changed
    copy; :meth:`with_duration` a shorter or longer one, checked as the file's ``duration``."""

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
    observer: ObserverGains
    controller: ControllerGains
    protection: ProtectionParams
    friction: dict | None
    events: tuple = ()
    description: str = ""
    plant_robot: Any = None
    plant: dict | None = None
    torque_rate_limit: np.ndarray | None = None
    resolved: dict | None = None

    def replace(self, **changes) -> "Scenario":
        """A copy with ``changes`` (e.g. ``events=()``, ``protection=sc.protection.replace(strategy=0)``); a
        ``duration`` goes through :meth:`with_duration` (checked; the events that would start after it left out), and
        events become a tuple."""
        if "events" in changes:
            changes["events"] = tuple(changes["events"])
        duration = changes.pop("duration", None)
        sc = dataclasses.replace(self, **changes)
        return sc if duration is None else sc.with_duration(duration, "duration")[0]

    def with_duration(self, duration, source: str = "--duration"):
        """A copy of another duration, with the checks the file's ``duration`` gets (finite, at least 10 periods, at
        most :data:`MAX_STEPS` periods), and the names of the events left out: those that would start after it, so
        that no event is reported "not detected" for never having happened."""
        later = [e.name for e in self.events if e.start >= float(duration)] if np.isfinite(float(duration)) else []
        kept = tuple(e for e in self.events if e.name not in later)
        d = check_duration(duration, self.dt, kept, source, "duration")
        return dataclasses.replace(self, duration=d, events=kept), later

    @property
    def true_robot(self):
        """The robot the simulation integrates: the ``[plant]`` table's, or the model itself."""
        return self.robot if self.plant_robot is None else self.plant_robot


def resolve_frame(robot, name: str, src, key: str) -> str:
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


#: The longest run (in control periods) a scenario may ask for: 10⁷ periods (2.8 h at 1 kHz) keep the logs of
#: both runs within a few GB.
MAX_STEPS = 10_000_000


def check_duration(duration, dt: float, events, src: str, key: str) -> float:
    """A run duration the simulation can do: finite, ≥ 10 periods, ≤ MAX_STEPS periods, after every event's start."""
    try:
        d = float(duration)
    except (TypeError, ValueError):
        raise ConfigError(src, key, duration, "a duration in s") from None
    if not np.isfinite(d) or d < 10 * dt:
        raise ConfigError(src, key, duration, f"a finite duration of at least 10 control periods ({10 * dt:g} s)")
    if d / dt > MAX_STEPS:
        raise ConfigError(src, key, duration, f"at most {MAX_STEPS:.0e} control periods ({MAX_STEPS * dt:g} s at dt = {dt:g} s)")
    for e in events:
        if e.start >= d:
            raise ConfigError(src, f"event '{e.name}'.start", e.start, f"a time before {key} = {d:g} s")
    return d


#: RK4's stability limit on the negative real axis (h λ ≤ 2.785); the plant step is kept below 2.5 / λ.
RK4_LIMIT = 2.5


def _check_friction_step(robot, q0, h: float, substeps: int, src: str) -> None:
    """Refuse a plant step that cannot integrate the arm's own friction: its rate on joint i,
    λ_i = (M⁻¹)_ii (F_v,i + F_c,i / v_c) (viscous plus the slope of F_c tanh(q̇/v_c) at rest), needs h λ_i ≤ 2.5
    (RK4). A light wrist with URDF damping of a few N m s/rad is the usual culprit."""
    Minv = np.linalg.inv(robot.mass_matrix(q0)).diagonal()
    lam = Minv * (robot.viscous + robot.coulomb / robot.coulomb_velocity)
    i = int(np.argmax(lam))
    if h * lam[i] > RK4_LIMIT:
        need = int(np.ceil(substeps * h * lam[i] / RK4_LIMIT))
        raise ConfigError(src, "substeps", substeps,
                          f"a plant step the arm's friction allows: joint '{robot.joint_names[i]}' (inertia "
                          f"{1 / Minv[i]:.3g} kg m^2 seen at q0, viscous {robot.viscous[i]:g}, Coulomb {robot.coulomb[i]:g} "
                          f"over v_c = {robot.coulomb_velocity[i]:g}) has a friction rate of {lam[i]:.3g} 1/s, so RK4 needs "
                          f"dt/substeps <= {RK4_LIMIT / lam[i] * 1e3:.3g} ms: raise 'substeps' to {need}, or lower that "
                          "friction or raise coulomb_velocity in the robot's sidecar")


def _check_limits(rb, ref, q0, duration: float, src: str) -> None:
    """The reference over the run and q0 stay within the URDF's position limits (named joint, value, limit)."""
    t = np.linspace(0.0, duration, 2001)
    q = ref.sample(t)[0]
    lo, hi = rb.q_min, rb.q_max
    for what, val, at in (("q0", q0[None, :], None), ("reference", q, t)):
        bad = (val < lo - 1e-9) | (val > hi + 1e-9)
        if bad.any():
            k, j = (int(x) for x in np.argwhere(bad)[0])
            when = "" if at is None else f" at t = {at[k]:.3g} s"
            raise ConfigError(src, what, round(float(val[k, j]), 6),
                              f"positions within joint '{rb.joint_names[j]}''s limits [{lo[j]:g}, {hi[j]:g}]{when}")


def _fit_limits(rb, ref: Reference, q0: np.ndarray, src: str) -> tuple[Reference, np.ndarray]:
    """``limits = "clip"``: q0 clipped into the limits, a sinusoid's amplitude and offset shrunk to fit them,
    waypoints clipped, each change warned about; a sampled or Fourier trajectory cannot be clipped smoothly."""
    import warnings

    lo, hi = rb.q_min, rb.q_max
    changes = []
    q_new = np.clip(q0, lo, hi)
    changes += [f"q0 of '{rb.joint_names[j]}' {q0[j]:.4g} -> {q_new[j]:.4g}" for j in np.flatnonzero(q_new != q0)]
    if ref.kind == "sinusoid":
        amp = np.abs(ref.amplitude)
        new_amp = np.where(np.isfinite(hi - lo), np.minimum(amp, 0.49 * (hi - lo)), amp)
        new_off = np.clip(ref.offset, lo + new_amp, hi - new_amp)
        for j in np.flatnonzero((new_amp != amp) | (new_off != ref.offset)):
            changes.append(f"reference of '{rb.joint_names[j]}': amplitude {amp[j]:.4g} -> {new_amp[j]:.4g}, "
                           f"offset {ref.offset[j]:.4g} -> {new_off[j]:.4g}")
        ref = Reference("sinusoid", amplitude=np.sign(ref.amplitude) * new_amp, omega=ref.omega, phase=ref.phase,
                        offset=new_off)
    elif ref.kind == "waypoints":
        P = np.clip(ref.positions, lo, hi)
        for j in np.flatnonzero((P != ref.positions).any(axis=0)):
            changes.append(f"waypoints of '{rb.joint_names[j]}' clipped into [{lo[j]:g}, {hi[j]:g}]")
        ref = Reference("waypoints", times=ref.times, positions=P)
    if changes:
        warnings.warn(f"{src}: limits = \"clip\": " + "; ".join(changes), stacklevel=3)
    return ref, q_new


def load_scenario(name_or_path: str | Path, *, robot: str | None = None, model: str | None = None,
                  protection: str | Path | None = None, clip: bool = False, strategy=None) -> Scenario:
    """Read and validate a scenario file (a bundled name or a path).

    Args:
        name_or_path: ``"paper-2dof"`` (see ``bundled_scenarios()``) or a TOML path.
        robot: Run the scenario on another robot (catalog name or URDF path) than its own.
        model: The model the observer and controller use instead of the scenario's robot, e.g. an
            identified URDF (same joints); the simulated arm stays the scenario's (with its ``[plant]``).
        protection: A TOML file whose ``[protection]`` table replaces the scenario's keys it sets
            (e.g. ``nsmo calibrate``'s thresholds).
        clip: Fit a reference and q0 that leave the joint limits into them, with a warning (as the file's
            ``limits = "clip"``), instead of refusing the scenario.
        strategy: The reaction, over the file's and the thresholds' (``nsmo run --strategy``; as
            :class:`~nsmo.detect.ProtectionParams` takes it).

    Raises:
        ConfigError, UnknownNameError, UrdfError: With the file, key and value.
    """
    bundled = bundled_scenarios()
    path = bundled.get(str(name_or_path), Path(name_or_path))
    if not path.is_file():
        raise UnknownNameError("scenario", str(name_or_path), list(bundled) + ["<path to a .toml file>"])
    return scenario_from_dict(load_toml(path), str(path), path.parent, name=path.stem, robot=robot, model=model,
                              protection=protection, clip=clip, strategy=strategy)


def _robots(top: Reader, src: str, base_dir: Path, robot, model):
    """The simulated arm and the model the loop uses (the same unless ``model`` is given), and the arm's name."""
    robot_name = robot or top.string("robot")
    if robot is None and robot_name.endswith(".urdf") and not Path(robot_name).is_absolute():
        robot_name = str((base_dir / robot_name).resolve())       # a URDF path is relative to the scenario file
    try:
        arm = load_robot(robot_name)
    except UnknownNameError as exc:
        raise ConfigError(src, "robot", robot_name, f"a robot name from `nsmo robots` or a URDF path ({exc})") from None
    rb = arm if model is None else load_robot(str(model))
    if rb.joint_names != arm.joint_names:
        raise ConfigError("--model", "model", str(model), f"a robot with the joints of {arm.name}, {list(arm.joint_names)}")
    return arm, rb, robot_name


def _protection(data: dict, src: str, protection, n: int, strategy=None) -> ProtectionParams:
    """The scenario's ``[protection]`` table, with the keys a thresholds file sets over it, and ``strategy`` over
    both where given (``nsmo run --strategy``)."""
    tables = [(data.get("protection", {}), src)]
    if protection is not None:
        extra = load_toml(Path(protection))
        if "protection" not in extra:
            raise ConfigError(str(protection), "protection", None, "a [protection] table")
        tables.append((extra["protection"], str(protection)))
    return ProtectionParams.from_tables(tables, n=n, **({} if strategy is None else {"strategy": strategy}))


def _check_ball_speeds(events, h: float, src: str) -> None:
    for i, e in enumerate(events):
        if e.kind != "ball":
            continue
        reach = e.radius + e.link_radius
        if e.speed * h > 0.5 * reach * MAX_SPLIT:
            raise ConfigError(src, f"events[{i}].speed", e.speed,
                              f"a speed the plant can follow: at {e.speed:g} m/s the ball moves "
                              f"{e.speed * h * 1e3:.3g} mm per plant step (dt/substeps = {h * 1e3:g} ms), more than "
                              f"{MAX_SPLIT} half contact reaches ({reach * 1e3:.3g} mm); the plant cuts its step while "
                              "a ball flies (a swept test), but not that finely: lower the speed or raise 'substeps'")


def scenario_from_dict(data: dict, source: str, base_dir: Path, *, name: str = "scenario", robot: str | None = None,
                       model: str | None = None, protection: str | Path | None = None, clip: bool = False,
                       strategy=None) -> Scenario:
    """A scenario from its parsed TOML document (what :func:`load_scenario` reads from a file; the generic scenario
    sized to a robot passes its document here directly). ``source`` names it in errors, relative paths are
    resolved against ``base_dir``, and ``name`` is the default of its ``name`` key; the rest as :func:`load_scenario`."""
    src = source
    top = Reader(src, data, "", _TOP)
    arm, rb, robot_name = _robots(top, src, base_dir, robot, model)
    n = rb.n
    dt = top.number("dt", 1e-3, positive=True)
    duration = top.number("duration", positive=True)
    substeps = top.number("substeps", 10, positive=True, integer=True)
    default = arm.encoder_counts or 2.0**16              # the robot sidecar's encoder_counts, else 2^16
    counts = top.number("encoder_counts", default, positive=True) if top.has("encoder_counts") else default
    if counts < 4:
        raise ConfigError(src, "encoder_counts", counts, "at least 4 counts per revolution")
    rate = top.vector("torque_rate_limit", n, None, nonneg=True)           # the drives' |du/dt|, N m/s
    if rate is not None and np.any(rate <= 0):
        raise ConfigError(src, "torque_rate_limit", data["torque_rate_limit"], f"a positive rate or {n} (N m/s)")
    readers = {k: Reader(src, data.get(k, {"kind": "sinusoid"} if k == "reference" else {}), k + ".", keys)
               for k, keys in (("reference", _REFERENCE), ("observer", _OBSERVER), ("controller", _CONTROLLER))}
    ref = _read_reference(readers["reference"], rb, base_dir)
    q0 = top.vector("q0", n, None)
    if q0 is None:
        q0 = ref(0.0)[0]
    try:
        og = _read_observer(readers["observer"], rb, dt, counts)
        cg = _read_controller(readers["controller"], rb, og)
    except DesignError as exc:            # e.g. a dt so small that the recommended Φ is singular
        raise ConfigError(src, "observer", f"dt = {dt:g}", f"gains the period allows ({exc})") from None
    prot = _protection(data, src, protection, n, strategy)
    if protection is not None:
        check_thresholds(protection, rb, dt=dt, gains=og, encoder_resolution=2 * np.pi / counts)
    fric = _read_friction(Reader(src, data["friction"], "friction.", _FRICTION), n) if "friction" in data else None
    plant_robot, plant = (None, None) if model is None else (arm, {"model": str(model)})
    if "plant" in data:
        plant_robot, plant = read_plant(Reader(src, data["plant"], "plant.", PLANT_KEYS), arm, base_dir)
        if model is not None:
            plant["model"] = str(model)
    events = _read_events(src, data.get("events", []), rb)
    duration = check_duration(duration, dt, events, src, "duration")
    _check_ball_speeds(events, dt / substeps, src)
    if clip or top.string("limits", "refuse", ("refuse", "clip")) == "clip":
        ref, q0 = _fit_limits(arm, ref, q0, src)
    _check_limits(arm, ref, q0, duration, src)
    _check_friction_step(plant_robot or rb, q0, dt / substeps, substeps, src)
    sc = Scenario(name=top.string("name", name), source=src, robot_name=robot_name, robot=rb, dt=dt,
                  duration=duration, substeps=substeps, encoder_counts=counts, reference=ref, q0=q0, observer=og,
                  controller=cg, protection=prot, friction=fric, events=tuple(events),
                  description=top.string("description", ""), plant_robot=plant_robot, plant=plant,
                  torque_rate_limit=rate)
    return dataclasses.replace(sc, resolved=_resolved(sc, arm, readers, model))


def _robot_key(name: str) -> str:
    """How a resolved scenario names a robot: a catalog name as it is, a URDF path made absolute."""
    from ..model.catalog import CATALOG

    return name if name in CATALOG else str(Path(name).resolve())


def _resolved(sc: Scenario, arm, readers: dict, model) -> dict:
    """The scenario with every default made explicit (what ``scenario.toml`` of a run folder holds)."""
    doc = {"name": sc.name, "description": sc.description, "robot": _robot_key(str(model) if model is not None else sc.robot_name), "dt": sc.dt,
           "duration": sc.duration, "substeps": sc.substeps, "encoder_counts": sc.encoder_counts, "q0": sc.q0}
    if sc.torque_rate_limit is not None:
        doc["torque_rate_limit"] = sc.torque_rate_limit
    ref = dict(readers["reference"].used)
    if ref.get("kind") == "trajectory":
        f = Path(ref["file"])
        ref["file"] = str(f if f.is_absolute() else (Path(sc.source).parent / f).resolve())
    r = sc.reference                                              # the values in force (after limits = "clip")
    if r.kind == "sinusoid":
        ref.update(amplitude=r.amplitude, omega=r.omega, phase=r.phase, offset=r.offset)
    elif r.kind == "waypoints":
        ref.update(times=r.times, positions=r.positions)
    doc["reference"] = ref
    obs = dict(readers["observer"].used)
    if obs.get("preset") == "recommended":                        # the values the design chose, explicit
        obs["bandwidth"], obs["boundary_layer"] = sc.observer.bandwidth, sc.observer.boundary_layer
    doc["observer"], doc["controller"] = obs, dict(readers["controller"].used)
    doc["protection"] = sc.protection.table()
    if sc.friction is not None:
        from .environment import PlantFriction

        doc["friction"] = {**{k: getattr(PlantFriction, k) for k in ("v_eps", "stick_velocity", "stick_time")},
                           **sc.friction}
    if sc.plant is not None:
        plant = {k: v for k, v in sc.plant.items() if k != "model"}
        if model is not None and "urdf" not in plant and arm.source is not None:
            plant["urdf"] = str(Path(arm.source).resolve())
        doc["plant"] = plant
    doc["events"] = [event_table(e) for e in sc.events]
    return doc


def scenario_toml(sc: Scenario) -> str:
    """The fully resolved scenario as TOML (``nsmo run`` writes it to ``scenario.toml``; ``nsmo run --scenario``
    reads it back to the same run)."""
    from .._toml import dumps

    doc = dict(sc.resolved)
    doc["duration"] = sc.duration
    doc["events"] = [event_table(e) for e in sc.events]
    return dumps(doc, f"nsmo scenario '{sc.name}', every key resolved (from {sc.source}).\n"
                      "Run it again with: nsmo run --scenario scenario.toml")


def _read_reference(rr: Reader, rb, base_dir: Path) -> Reference:
    """``[reference]``: a sinusoid per joint, waypoints joined by quintic segments, a sampled trajectory
    (``file``: an ``nsmo excite`` CSV, relative to the scenario file) or a Fourier series (``period``, ``a``,
    ``b``, ``offset``)."""
    n, src = rb.n, rr.src
    kind = rr.string("kind", "sinusoid", ("sinusoid", "waypoints", "trajectory", "fourier"))
    if kind == "trajectory":
        f = Path(rr.string("file"))
        return read_trajectory(f if f.is_absolute() else base_dir / f, rb.joint_names, source=(src, "reference.file"))
    if kind == "fourier":
        coef = {}
        for k in ("a", "b"):
            try:
                coef[k] = np.array(rr.t.get(k), dtype=float)
            except (TypeError, ValueError):
                coef[k] = None
            if coef[k] is None or coef[k].ndim != 2 or coef[k].shape[0] != n or not np.isfinite(coef[k]).all():
                raise ConfigError(src, f"reference.{k}", rr.t.get(k), f"{n} lists (one per joint) of the harmonics' coefficients")
        if coef["a"].shape != coef["b"].shape:
            raise ConfigError(src, "reference.b", rr.t.get("b"), f"the shape of reference.a, {coef['a'].shape}")
        series = FourierTrajectory(coef["a"], coef["b"], rr.vector("offset", n, rb.neutral()),
                                   rr.number("period", positive=True))
        return Reference("fourier", series=series)
    if kind == "sinusoid":
        amp = rr.vector("amplitude", n, np.zeros(n))
        # default offset: q = 0, moved inside the limits by the amplitude where the range allows it
        lo, hi = rb.q_min + np.abs(amp), rb.q_max - np.abs(amp)
        middle = np.where(np.isfinite(rb.q_min) & np.isfinite(rb.q_max), 0.5 * (np.nan_to_num(rb.q_min) +
                                                                                np.nan_to_num(rb.q_max)), 0.0)
        centre = np.where(lo <= hi, np.clip(0.0, lo, np.maximum(lo, hi)), middle)
        return Reference("sinusoid", amplitude=amp,
                         omega=rr.vector("omega", n, np.ones(n)), phase=rr.vector("phase", n, np.zeros(n)),
                         offset=rr.vector("offset", n, centre))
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
    return Reference("waypoints", times=times, positions=P)


def _read_observer(orr: Reader, rb, dt: float, counts: float) -> ObserverGains:
    """``[observer]``: the recommended design (:func:`nsmo.design_observer`) or the paper's preset."""
    preset = orr.string("preset", "recommended", ("recommended", "paper"))
    if preset == "paper":
        return ObserverGains.paper(rb.n, switching=orr.string("switching", "sign", ("sign", "sat", "tanh")),
                                   boundary_layer=orr.number("boundary_layer", 5e-5, positive=True),
                                   substeps=orr.number("substeps", 1, positive=True, integer=True))
    return design_observer(
        rb, dt, bandwidth=orr.number("bandwidth", 0.0, positive=True) if orr.has("bandwidth") else None,
        phi_ratio=orr.number("phi_ratio", 0.002, positive=True), f_M=orr.number("f_M", 20.0, nonneg=True),
        f_m=orr.number("f_m", 100.0, nonneg=True), zeta=orr.number("zeta", 0.1, nonneg=True),
        switching=orr.string("switching", "sat", ("sign", "sat", "tanh")),
        boundary_layer=orr.number("boundary_layer", 1.0, positive=True) if orr.has("boundary_layer") else None,
        substeps=orr.number("substeps", 1, positive=True, integer=True),
        encoder_resolution=2 * np.pi / counts)


def _read_controller(cr: Reader, rb, og: ObserverGains) -> ControllerGains:
    """``[controller]``: the recommended design (:func:`nsmo.design_controller`) or the paper's preset."""
    n, src = rb.n, cr.src
    cpreset = cr.string("preset", "recommended", ("recommended", "paper"))
    sw = cr.string("switching", "sat", ("sign", "sat", "tanh"))
    bl = cr.number("boundary_layer", 0.05, positive=True)
    inj = cr.string("injection", "none" if cpreset == "recommended" else "printed", ("printed", "effective", "none"))
    if cpreset == "paper":
        if n != 2:
            raise ConfigError(src, "controller.preset", "paper", "'recommended' (the paper's K is for 2 joints)")
        return ControllerGains.paper(og, switching=sw, boundary_layer=bl, injection=inj,
                                     rho=cr.number("rho", 0.0, nonneg=True) if cr.has("rho") else None)
    poles = cr.vector("poles", None, np.array([-20.0, -40.0]), length=2)
    if np.any(poles >= 0):
        raise ConfigError(src, "controller.poles", poles.tolist(), "two negative poles (rad/s)")
    return design_controller(rb, og, poles=poles, rho=cr.vector("rho", n, np.full(n, 0.5), nonneg=True),
                             switching=sw, boundary_layer=bl, injection=inj)


def _read_friction(fr: Reader, n: int) -> dict[str, Any]:
    """``[friction]``: the true plant's friction beyond the model's (:class:`~nsmo.sim.environment.PlantFriction`)."""
    fric = {"coulomb": fr.vector("coulomb", n, np.zeros(n), nonneg=True),
            "static": fr.vector("static", n, np.zeros(n), nonneg=True),
            "drag": fr.vector("drag", n, np.zeros(n), nonneg=True),
            "load": fr.vector("load", n, np.zeros(n), nonneg=True)}
    for k in ("v_eps", "stick_velocity", "stick_time"):
        if fr.has(k):
            fric[k] = fr.number(k, positive=True)
    if fr.has("stribeck_velocity"):
        fric["stribeck_velocity"] = fr.number("stribeck_velocity", nonneg=True)
    if fr.has("stick"):
        if not isinstance(fr.t["stick"], bool):
            raise ConfigError(fr.src, fr.key("stick"), fr.t["stick"], "true or false")
        fric["stick"] = fr.t["stick"]
    return fric


def event_table(e) -> dict:
    """An event as its ``[[events]]`` table (every key the file reader knows, with the values in force)."""
    table = {"kind": e.kind, **{k: getattr(e, k) for k in _EVENT_ORDER[e.kind]}}
    if e.kind == "wall":                # a wall placed ahead, standing to the end of the run: those keys left out
        table = {k: v for k, v in table.items() if v is not None and not (k == "end" and v == np.inf)}
    return table


def _default(cls, name: str):
    """The default of an event class's field: the one place an event's defaults are written."""
    return next(f.default for f in dataclasses.fields(cls) if f.name == name)


def _read_wall(er: Reader, src: str, i: int, name: str, start: float, frame: str) -> Wall:
    """One ``kind = "wall"`` event (:class:`~nsmo.sim.environment.Wall`)."""
    end = er.number("end", np.inf, positive=True)
    if end <= start:
        raise ConfigError(src, f"events[{i}].end", end, f"a time after start = {start}")
    normal, plane = er.vector("normal", None, None, length=3), er.vector("plane", None, None, length=3)
    if (normal is None) != (plane is None):
        raise ConfigError(src, f"events[{i}].{'normal' if normal is None else 'plane'}", None,
                          "both 'normal' and 'plane' (a wall in world axes), or neither (placed 'gap' ahead)")
    if normal is not None and np.linalg.norm(normal) == 0:
        raise ConfigError(src, f"events[{i}].normal", normal.tolist(), "a non-zero 3-vector (world axes)")
    return Wall(name=name, start=start, end=end, frame=frame, offset=er.vector("offset", None, np.zeros(3), length=3),
                gap=er.number("gap", _default(Wall, "gap"), nonneg=True),
                stiffness=er.number("stiffness", _default(Wall, "stiffness"), positive=True),
                damping=er.number("damping", _default(Wall, "damping"), nonneg=True), normal=normal, plane=plane)


def _segment(rb, frame: str, raw, src: str, key: str) -> tuple:
    """A ball's or a push's link segment: two points of the frame, or the link's default
    (:func:`nsmo.model.surface.link_segment`)."""
    if raw is None:
        return link_segment(rb, frame)
    try:
        seg = tuple(np.array(s_, dtype=float).reshape(3) for s_ in raw)
        assert len(seg) == 2 and all(np.isfinite(s_).all() for s_ in seg)
    except (TypeError, ValueError, AssertionError):
        raise ConfigError(src, key, raw, "two 3-vectors [[x,y,z],[x,y,z]]") from None
    return seg


def _along(er: Reader, src: str, i: int, cls) -> tuple[np.ndarray, float]:
    """A ball's or a push's ``direction`` (a non-zero 3-vector in the link's frame) and ``at`` (in [0, 1])."""
    direction = er.vector("direction", None, None, length=3)
    if direction is None or np.linalg.norm(direction) == 0:
        raise ConfigError(src, f"events[{i}].direction", None if direction is None else direction.tolist(),
                          "a non-zero 3-vector in the link's frame (missing key)")
    at = er.number("at", _default(cls, "at"), nonneg=True)
    if at > 1:
        raise ConfigError(src, f"events[{i}].at", at, "a fraction in [0, 1] along the link")
    return direction, at


def _read_push(er: Reader, src: str, i: int, name: str, start: float, frame: str, rb, segment) -> Push:
    """One ``kind = "push"`` event (:class:`~nsmo.sim.environment.Push`)."""
    end = er.number("end", positive=True)
    if end <= start:
        raise ConfigError(src, f"events[{i}].end", end, f"a time after start = {start}")
    direction, at = _along(er, src, i, Push)
    return Push(name=name, start=start, end=end, frame=frame, force=er.number("force", nonneg=True),
                direction=direction, segment=_segment(rb, frame, segment, src, f"events[{i}].segment"), at=at,
                shape=er.string("shape", _default(Push, "shape"), ("constant", "pulse", "ramp")),
                radius=er.number("radius", 0.0, nonneg=True), across=er.boolean("across", False))


def _read_events(src: str, raw: Any, rb) -> list:
    """``[[events]]``: ropes, balls, walls and torque events, as objects of their classes (a run binds copies)."""
    n = rb.n
    events = []
    if not isinstance(raw, list):
        raise ConfigError(src, "events", raw, "an array of tables [[events]]")
    names = set()
    for i, ev in enumerate(raw):
        if not isinstance(ev, dict):
            raise ConfigError(src, f"events[{i}]", ev, "a table")
        kind = ev.get("kind")
        if not isinstance(kind, str) or kind not in _EVENT:
            raise ConfigError(src, f"events[{i}].kind", kind, "'rope', 'ball', 'wall', 'push' or 'torque'")
        er = Reader(src, ev, f"events[{i}].", _EVENT[kind])
        name = er.string("name", f"{kind}{i + 1}")
        if name in names:
            raise ConfigError(src, f"events[{i}].name", name, "a name not used by another event")
        names.add(name)
        start = er.number("start", nonneg=True)
        if kind == "torque":
            end = er.number("end", positive=True)
            if end <= start:
                raise ConfigError(src, f"events[{i}].end", end, f"a time after start = {start}")
            torque = er.vector("torque", n, length=None)
            if torque is None:
                raise ConfigError(src, f"events[{i}].torque", None, f"{n} joint torques (missing key)")
            events.append(TorqueEvent(name=name, start=start, end=end, torque=torque,
                                      shape=er.string("shape", "constant", ("constant", "pulse", "ramp"))))
            continue
        frame = resolve_frame(rb, er.string("frame", "@link:mid" if kind in ("ball", "push") else "@end_effector"), src,
                               f"events[{i}].frame")
        if kind == "wall":
            events.append(_read_wall(er, src, i, name, start, frame))
            continue
        if kind == "push":
            events.append(_read_push(er, src, i, name, start, frame, rb, ev.get("segment")))
            continue
        cls = Rope if kind == "rope" else Ball
        stiff = er.number("stiffness", _default(cls, "stiffness"), nonneg=True)
        damp = er.number("damping", _default(cls, "damping"), nonneg=True)
        if kind == "rope":
            end = er.number("end", positive=True)
            if end <= start:
                raise ConfigError(src, f"events[{i}].end", end, f"a time after start = {start}")
            anchor = er.vector("anchor", None, None, length=3)
            events.append(Rope(name=name, start=start, end=end, frame=frame, stiffness=stiff, damping=damp,
                               length=er.number("length", _default(Rope, "length"), positive=True), anchor=anchor,
                               pull=er.number("pull", _default(Rope, "pull"), nonneg=True),
                               rise=er.number("rise", _default(Rope, "rise"), nonneg=True),
                               offset=er.vector("offset", None, np.zeros(3), length=3)))
        else:
            seg = _segment(rb, frame, ev.get("segment"), src, f"events[{i}].segment")
            direction, at = _along(er, src, i, Ball)
            events.append(Ball(name=name, start=start, frame=frame, segment=seg, at=at, direction=direction,
                               speed=er.number("speed", _default(Ball, "speed"), positive=True),
                               mass=er.number("mass", _default(Ball, "mass"), positive=True),
                               radius=er.number("radius", _default(Ball, "radius"), positive=True),
                               link_radius=er.number("link_radius", _default(Ball, "link_radius"), nonneg=True),
                               gap=er.number("gap", _default(Ball, "gap"), nonneg=True), stiffness=stiff, damping=damp))
    return events
