r"""A sweep file: a base scenario, one collision per run, the parameters that vary, and how many draws.

.. code-block:: toml

    name = "my-sweep"
    scenario = "ur5-model-error"          # a bundled scenario, or a path relative to this file
    duration = 3.0                        # each run's length, s (the scenario's own events are replaced)
    draws = 20                            # seeded random draws per grid point
    seed = 1
    observers = ["smo", "momentum", "kalman"]
    protected = false                     # flags only (the detector is measured); true: the scenario's reaction
    model = "identified"                  # optional: a URDF the loop uses, or the plant identified as the bring-up
                                          # does (nsmo.sweep.prepare); default the scenario's robot
    plant = "scenario"                    # or "model": the scenario's [plant] and [friction] dropped (plant = model)

    [calibration]                         # every observer's thresholds, from one contact-free run
    duration = 8.0
    margin = 1.5

    [isolation]                           # optional: each observer's flagged contact isolated (nsmo.detect.isolation)
    contact = "push"                      # or "pull"
    radius = 0.06                         # the candidate surface: a capsule of this radius per link (the simulator's)
    spacing = 0.01                        # m between candidate points

    [event]                               # the collision of every run: an [[events]] table of a scenario
    kind = "push"
    start = 1.5
    end = 1.6
    direction = [0.0, 1.0, 0.0]

    [grid]                                # every combination, each run `draws` times
    "event.force" = [10.0, 20.0, 40.0]
    "event.frame" = ["@link:1", "@link:2"]

    [random]                              # drawn per run from its own seed
    "event.start" = { uniform = [1.5, 2.5] }
    "event.direction" = { direction = true }
    "plant.mass_scale" = { uniform = [1.05, 1.15] }

A parameter is a dotted key into the scenario document (``plant.mass_scale``, ``observer.bandwidth``,
``protection.strategy``, ``encoder_counts``, ...) or into the sweep's ``[event]`` (``event.force``; and
``event.duration``, which sets ``end = start + duration``), or ``threshold_factor`` (every observer's calibrated
thresholds scaled). Distributions: ``uniform``, ``loguniform`` ``[lower, upper]``, ``normal`` ``[mean, std]``,
``integers`` ``[lower, upper]`` (both included), ``choice`` (a list), ``direction = true`` (a unit 3-vector, uniform
on the sphere). Run i takes grid point ``i mod G`` (G combinations) and draws its random values from
``numpy.random.SeedSequence([seed, i])``: every run is reproducible from the file and its index alone, whatever the
executor and the number of workers.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .._toml import Reader, load_toml, plain
from ..errors import ConfigError, UnknownNameError
from ..sim.scenario import bundled_scenarios

__all__ = ["ISOLATION_METRICS", "KEPT", "METRICS", "OBSERVERS", "RUN_METRICS", "Sweep", "bundled_sweeps", "load_sweep", "sweep_listing"]

#: The observers a sweep compares on identical readings (docs/sweeps.md gives each one's tuning rule).
OBSERVERS = ("smo", "momentum", "kalman")
#: Per-observer figures of a row (``<observer>.<metric>``; :mod:`nsmo.sweep.evaluate` says what each is).
METRICS = ("detected", "latency_s", "false_alarm_s", "peak_ratio", "half_s", "rms_Nm")
#: Per-run figures of a row.
RUN_METRICS = ("contact_s", "peak_force_N", "peak_joint_torque_Nm", "joint", "quiet_s", "wall_s")
#: Per-observer figures of contact isolation, with an ``[isolation]`` table (``<observer>.iso_<metric>``).
ISOLATION_METRICS = ("iso_resolved", "iso_link_ok", "iso_point_err_m", "iso_force_err", "iso_angle_deg",
                     "iso_residual", "iso_spread_m")
#: The figures every row keeps whatever ``metrics`` says (the reports need them).
KEPT = ("detected", "latency_s", "false_alarm_s", "contact_s", "quiet_s", "wall_s")
_TOP = {"name", "description", "scenario", "plant", "model", "duration", "draws", "seed", "observers", "metrics",
        "protected", "calibration", "isolation", "event", "grid", "random"}
_CALIBRATION = {"duration", "margin", "warmup"}
_ISOLATION = {"contact", "radius", "spacing", "resolution"}
#: The scenario document's tables and top-level keys a parameter may name (as a scenario file has them).
_TABLES = {"reference", "observer", "controller", "protection", "friction", "plant"}
_SCALARS = {"dt", "substeps", "encoder_counts", "q0", "torque_rate_limit"}
_DISTRIBUTIONS = {"uniform", "loguniform", "normal", "integers", "choice", "direction"}


def bundled_sweeps() -> dict[str, Path]:
    """Bundled sweep names and files."""
    folder = Path(str(resources.files("nsmo.sweep") / "sweeps"))
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


def sweep_listing() -> str:
    """``nsmo sweep --list``: one line per bundled sweep (name, runs, description)."""
    lines = []
    for name, path in bundled_sweeps().items():
        sw = load_sweep(path)
        lines.append(f"{name:18s} {sw.runs:6d} runs  {sw.description}")
    return "\n".join(lines)


def _distribution(src: str, key: str, spec: Any) -> dict:
    """A ``[random]`` entry, checked: one distribution and its arguments."""
    where = f"random.{key}"
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in _DISTRIBUTIONS:
        raise ConfigError(src, where, spec, "one of { uniform = [a, b] }, { loguniform = [a, b] }, "
                                            "{ normal = [mean, std] }, { integers = [a, b] }, { choice = [...] }, "
                                            "{ direction = true }")
    kind, arg = next(iter(spec.items()))
    if kind == "direction":
        if arg is not True:
            raise ConfigError(src, f"{where}.direction", arg, "true (a unit 3-vector, uniform on the sphere)")
        return {"kind": kind}
    if kind == "choice":
        if not isinstance(arg, list) or not arg:
            raise ConfigError(src, f"{where}.choice", arg, "a non-empty list of values")
        return {"kind": kind, "values": arg}
    ok = (isinstance(arg, list) and len(arg) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                         and np.isfinite(x) for x in arg))
    if not ok:
        raise ConfigError(src, f"{where}.{kind}", arg, "two finite numbers")
    a, b = (float(x) for x in arg)
    if kind == "normal":
        if b < 0:
            raise ConfigError(src, f"{where}.normal", arg, "[mean, std] with std >= 0")
    elif a > b:
        raise ConfigError(src, f"{where}.{kind}", arg, "[lower, upper] with lower <= upper")
    if kind == "loguniform" and a <= 0:
        raise ConfigError(src, f"{where}.loguniform", arg, "[lower, upper] with lower > 0")
    if kind == "integers" and not (a.is_integer() and b.is_integer()):
        raise ConfigError(src, f"{where}.integers", arg, "two integers")
    return {"kind": kind, "a": a, "b": b}


def _sample(dist: dict, rng: np.random.Generator) -> Any:
    kind = dist["kind"]
    if kind == "uniform":
        return float(rng.uniform(dist["a"], dist["b"]))
    if kind == "loguniform":
        return float(np.exp(rng.uniform(np.log(dist["a"]), np.log(dist["b"]))))
    if kind == "normal":
        return float(rng.normal(dist["a"], dist["b"]))
    if kind == "integers":
        return int(rng.integers(int(dist["a"]), int(dist["b"]) + 1))
    if kind == "choice":
        return copy.deepcopy(dist["values"][int(rng.integers(len(dist["values"])))])
    d = rng.normal(size=3)
    return (d / np.linalg.norm(d)).tolist()


def _boolean(src: str, data: dict, key: str, default: bool) -> bool:
    value = data.get(key, default)
    if not isinstance(value, bool):
        raise ConfigError(src, key, value, "true or false")
    return value


def _check_key(src: str, table: str, key: str) -> None:
    """A parameter's dotted key names something a run can set (else a ConfigError naming it)."""
    head, _, rest = key.partition(".")
    if key == "threshold_factor" or head == "event" and rest or head in _TABLES and rest or key in _SCALARS:
        return
    raise ConfigError(src, f"{table}.{key}", None,
                      "a parameter: 'event.<key>' (the [event] table), '<table>.<key>' for a scenario table ("
                      + ", ".join(sorted(_TABLES)) + "), a scenario key (" + ", ".join(sorted(_SCALARS))
                      + "), or 'threshold_factor'")


@dataclass(frozen=True)
class Sweep:
    """A parsed, checked sweep file (:func:`load_sweep`; module docstring for the format)."""

    name: str
    source: str
    description: str
    scenario_path: str
    base: dict                   # the base scenario's document (its own events dropped)
    event: dict                  # the [event] table
    grid: dict                   # parameter -> list of values
    random: dict                 # parameter -> distribution
    draws: int
    seed: int
    duration: float | None
    model: str | None
    observers: tuple
    metrics: tuple | None
    protected: bool = False      # run the scenario's reaction (else flags only: the detector is measured)
    calibration: dict = field(default_factory=dict)
    isolation: dict | None = None  # the [isolation] table: each flagged contact isolated

    @property
    def grid_points(self) -> list[dict]:
        """Every combination of the grid's values, in the file's order (the last parameter varies fastest)."""
        keys = list(self.grid)
        return [dict(zip(keys, combo)) for combo in itertools.product(*(self.grid[k] for k in keys))]

    @property
    def runs(self) -> int:
        """How many runs the sweep has: grid points × draws."""
        return len(self.grid_points) * self.draws

    def parameters(self, index: int) -> dict:
        """Run ``index``'s parameter values: its grid point's, then its random draws (from SeedSequence([seed,
        index]), in the file's order)."""
        if not 0 <= index < self.runs:
            raise ConfigError(self.source, "index", index, f"a run index in [0, {self.runs})")
        points = self.grid_points
        values = dict(points[index % len(points)])
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, index]))
        for key, dist in self.random.items():
            values[key] = _sample(dist, rng)
        return values

    def document(self, values: dict) -> tuple[dict, float]:
        """The scenario document of a run with these parameter values, and its threshold factor."""
        doc = copy.deepcopy(self.base)
        event = copy.deepcopy(self.event)
        factor = 1.0
        for key, value in values.items():
            head, _, rest = key.partition(".")
            if key == "threshold_factor":
                factor = float(value)
            elif head == "event":
                event[rest] = value
            elif head in _TABLES:
                doc.setdefault(head, {})[rest] = value
            else:
                doc[key] = value
        if "duration" in event:
            event["end"] = event["start"] + event.pop("duration")
        event.setdefault("name", "collision")
        doc["events"] = [event]
        return doc, factor

    def fingerprint(self) -> str:
        """What makes two sweeps the same: a hash of everything that sets their runs (not the name, description or
        the metrics kept)."""
        key = {k: getattr(self, k) for k in ("base", "event", "grid", "random", "draws", "seed", "duration", "model",
                                             "observers", "calibration", "protected")}
        if self.isolation is not None:       # (a sweep without one keeps the fingerprint it had before the key)
            key["isolation"] = self.isolation
        return hashlib.sha256(json.dumps(plain(key), sort_keys=True, default=str).encode()).hexdigest()[:16]


def load_sweep(name_or_path: str | Path) -> Sweep:
    """Read and check a sweep file (a bundled name, see ``nsmo sweep --list``, or a path).

    Raises:
        ConfigError, UnknownNameError: With the file, key and value (before any run starts).
    """
    bundled = bundled_sweeps()
    path = bundled.get(str(name_or_path), Path(name_or_path))
    if not path.is_file():
        raise UnknownNameError("sweep", str(name_or_path), list(bundled) + ["<path to a .toml file>"])
    src = str(path)
    data = load_toml(path)
    top = Reader(src, data, "", _TOP)
    scen = top.string("scenario")
    scen_path = bundled_scenarios().get(scen) or (path.parent / scen)
    if not Path(scen_path).is_file():
        raise ConfigError(src, "scenario", scen, "a bundled scenario (nsmo scenarios) or a scenario file")
    base = load_toml(Path(scen_path))
    base.pop("events", None)
    if top.string("plant", "scenario", ("scenario", "model")) == "model":    # the simulated arm is the model itself
        base.pop("plant", None)
        base.pop("friction", None)
    duration = top.number("duration", positive=True) if top.has("duration") else None
    if duration is not None:
        base["duration"] = duration
    model = top.string("model") if top.has("model") else None
    if model is not None and model != "identified" and not Path(model).is_absolute():
        model = str((path.parent / model).resolve())
    observers = data.get("observers", list(OBSERVERS))
    if not isinstance(observers, list) or not observers or any(o not in OBSERVERS for o in observers) \
            or len(set(observers)) != len(observers):
        raise ConfigError(src, "observers", observers, "a list of distinct observers from " + ", ".join(OBSERVERS))
    metrics = data.get("metrics")
    if metrics is not None and (not isinstance(metrics, list) or any(m not in METRICS + RUN_METRICS for m in metrics)):
        raise ConfigError(src, "metrics", metrics, "a list of figures from " + ", ".join(METRICS + RUN_METRICS))
    if metrics is not None:
        metrics = list(dict.fromkeys([*metrics, *KEPT]))
    event = data.get("event")
    if not isinstance(event, dict):
        raise ConfigError(src, "event", event, "an [event] table (an [[events]] table of a scenario)")
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise ConfigError(src, "grid", grid, "a table of parameter = [values]")
    for key, values in grid.items():
        _check_key(src, "grid", key)
        if not isinstance(values, list) or not values:
            raise ConfigError(src, f"grid.{key}", values, "a non-empty list of values")
    rnd = data.get("random", {})
    if not isinstance(rnd, dict):
        raise ConfigError(src, "random", rnd, "a table of parameter = { distribution = ... }")
    random = {}
    for key, spec in rnd.items():
        _check_key(src, "random", key)
        if key in grid:
            raise ConfigError(src, f"random.{key}", spec, "a parameter not also in [grid]")
        random[key] = _distribution(src, key, spec)
    cal = Reader(src, data.get("calibration", {}), "calibration.", _CALIBRATION)
    calibration = {"duration": cal.number("duration", 8.0, positive=True),
                   "margin": cal.number("margin", 1.5, positive=True),
                   "warmup": cal.number("warmup", 1.0, nonneg=True)}
    isolation = None
    if "isolation" in data:
        iso = Reader(src, data["isolation"], "isolation.", _ISOLATION)
        isolation = {"contact": iso.string("contact", "push", ("push", "pull")),
                     "radius": iso.number("radius", 0.05, positive=True),
                     "spacing": iso.number("spacing", 0.01, positive=True),
                     "resolution": iso.number("resolution", 0.03, positive=True)}
    return Sweep(name=top.string("name", path.stem), source=src, description=top.string("description", ""),
                 scenario_path=str(scen_path), base=base, event=dict(event), grid=grid, random=random,
                 draws=int(top.number("draws", 1, positive=True, integer=True)),
                 seed=int(top.number("seed", 0, nonneg=True, integer=True)), duration=duration, model=model,
                 observers=tuple(observers), metrics=None if metrics is None else tuple(metrics),
                 protected=_boolean(src, data, "protected", False),
                 calibration=calibration, isolation=isolation)
