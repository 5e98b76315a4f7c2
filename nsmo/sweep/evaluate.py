r"""One run of a sweep: its scenario simulated once, every observer replayed on the same readings, one row of figures.

The closed loop runs the scenario's sliding mode observer (its estimate is the ``smo`` column); the momentum
observer and the disturbance Kalman filter are replayed afterwards on the readings y_k and the torques u_{k−1} the
loop saw (:func:`replay`), so the three judge identical data. Each is tuned by one rule from the scenario's observer
bandwidth ω: the SMO's triple pole at −ω (:func:`nsmo.design.design_observer`); the momentum observer's
K_O = ω/3 (the same mean delay, 3/ω, as a first-order lag); the Kalman filter's random walk set for that mean
delay (:mod:`nsmo.estimation.kalman`). Each observer's thresholds come from one contact-free calibration run
(:func:`calibrate_observers`): τ_s,i = margin · max |τ̂_d,i| after the warm-up, with the scenario's debounce,
hysteresis and hold.

A row's columns (docs/sweeps.md): ``index``; ``p.<parameter>`` (lists as JSON text); ``error`` ("" when the run
worked); ``contact_s``, ``peak_force_N``, ``peak_joint_torque_Nm``, ``joint`` (the most loaded), ``quiet_s``
(contact-free time after the warm-up, for false alarms per hour), ``wall_s``; and per observer ``<obs>.detected`` (a flag rose in the contact's window,
from its onset to EVENT_MARGIN_S after its end: a flag already up at the onset is a false alarm, not a detection),
``<obs>.latency_s`` (onset to that rise), ``<obs>.false_alarm_s``, ``<obs>.peak_ratio`` (largest |τ̂_d,i|/τ_s,i in the contact's
window), ``<obs>.half_s`` (onset to the estimate's first half of the true peak on the most loaded joint),
``<obs>.rms_Nm`` (error RMS against the true τ_d over every joint, after the warm-up); with an ``[isolation]`` table
also ``link`` (the touched link's joint) and per observer the contact isolated over its first flagged interval
(:mod:`nsmo.detect.isolation`) against the simulator's: ``<obs>.iso_resolved``, ``iso_link_ok``,
``iso_point_err_m``, ``iso_force_err`` (estimated over true peak, minus 1), ``iso_angle_deg``, ``iso_residual`` (σ)
and ``iso_spread_m``. Every figure is a float
(``detected`` 1 or 0, ``joint`` the index, −1 without contact; NaN where there is none, e.g. no flag, no latency).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from ..detect import ProtectionParams
from ..detect.flag import flag_record
from ..detect.isolation import ContactIsolator
from ..errors import ConfigError
from ..estimation import DisturbanceKalmanFilter, MomentumObserver
from ..model.surface import ContactSurface
from ..report.metrics import EVENT_MARGIN_S, contact_errors, event_windows
from ..report.sweep import arrow
from ..sim import run_scenario
from ..sim.environment import contact_link
from ..sim.scenario import scenario_from_dict
from .spec import ISOLATION_METRICS, METRICS, RUN_METRICS, Sweep

__all__ = ["build_scenario", "calibrate_observers", "column_types", "contact_interval", "evaluate_run",
           "observer_flags", "replay", "row_columns"]


def build_scenario(sweep: Sweep, values: dict, *, calibration: bool = False):
    """The scenario of a run with these parameter values (or, with ``calibration``, the sweep's contact-free
    calibration run: the base scenario without events, for ``[calibration] duration``), and its threshold factor."""
    doc, factor = sweep.document(values)
    if calibration:
        doc.pop("events")
        doc["duration"] = sweep.calibration["duration"]
    try:
        sc = scenario_from_dict(doc, sweep.scenario_path, Path(sweep.scenario_path).parent, name=sweep.name,
                                model=sweep.model, strategy=None if sweep.protected else 0)
    except ConfigError as exc:
        raise ConfigError(sweep.source, _parameter_key(exc.key, values), exc.value, exc.expected) from None
    return sc, factor


def _parameter_key(key: str, values: dict) -> str:
    """A scenario key as the sweep names it (``events[0].force`` is ``event.force``)."""
    if key.startswith("events[0]."):
        key = "event." + key[len("events[0]."):]
    return f"{key} (parameter)" if key in values else key


def bandwidth(sc) -> float:
    """The scenario observer's bandwidth ω, which tunes all three observers."""
    w = sc.observer.bandwidth
    if not (np.isfinite(w) and w > 0):
        raise ConfigError(sc.source, "observer", sc.observer.name, "an observer with a bandwidth (preset = "
                                                                   "\"recommended\"): it tunes the three observers")
    return float(w)


def make_observer(kind: str, sc):
    """The momentum observer (K_O = ω/3) or the disturbance Kalman filter (mean delay 3/ω) of a scenario."""
    w = bandwidth(sc)
    if kind == "momentum":
        return MomentumObserver(sc.robot, w / 3.0, sc.dt)
    return DisturbanceKalmanFilter(sc.robot, sc.dt, w, encoder_resolution=2 * np.pi / sc.encoder_counts, q0=sc.q0)


def replay(observer, y: np.ndarray, u: np.ndarray) -> np.ndarray:
    """τ̂_d of an observer over readings y (m, n), given at sample k the torque that acted over the period that
    just ended, u_{k−1} (as the control cycle gives it); started at rest at y_0."""
    out = np.zeros_like(y)
    observer.reset(y[0])
    for k in range(1, y.shape[0]):
        observer.advance(y[k], u[k - 1])
        out[k] = observer.estimate.tau_d
    return out


def _estimates(sweep: Sweep, sc, log) -> dict:
    S = log.signals
    out = {}
    for kind in sweep.observers:
        out[kind] = S["tau_d_hat"] if kind == "smo" else replay(make_observer(kind, sc), S["y"], S["u"])
    return out


def calibrate_observers(sweep: Sweep) -> dict:
    """Each observer's static thresholds from the sweep's contact-free calibration run (module docstring):
    ``{observer: [τ_s per joint]}``, and ``"joints"``."""
    sc, _ = build_scenario(sweep, {}, calibration=True)
    log = run_scenario(sc, protected=False)
    t = log.signals["t"]
    after = t >= sweep.calibration["warmup"]
    if not after.any():
        raise ConfigError(sweep.source, "calibration.warmup", sweep.calibration["warmup"],
                          f"a warm-up shorter than the calibration run ({sweep.calibration['duration']} s)")
    out = {"joints": list(sc.robot.joint_names)}
    for kind, est in _estimates(sweep, sc, log).items():
        peak = np.abs(est[after]).max(axis=0)
        out[kind] = (sweep.calibration["margin"] * np.maximum(peak, 1e-9)).tolist()
    return out


def _kind(values) -> str:
    """How a parameter's values are stored: ``float``, ``int``, ``str`` or ``json`` (lists, or mixed values)."""
    if all(isinstance(v, str) for v in values):
        return "str"
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "int"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return "float"
    return "json"


def _parameter_kinds(sweep: Sweep) -> dict:
    kinds = {k: _kind(v) for k, v in sweep.grid.items()}
    for k, d in sweep.random.items():
        kinds[k] = {"integers": "int", "direction": "json", "choice": None}.get(d["kind"], "float") or _kind(d["values"])
    return kinds


def _value(v, kind: str):
    if kind == "json":
        return json.dumps(v)
    return float(v) if kind == "float" else v


def column_types(sweep: Sweep) -> dict:
    """Every column of a sweep's rows (:func:`row_columns`) and its Arrow type, fixed by the sweep file (so that
    every part file of a folder has one schema)."""
    pa, _ = arrow()
    types_of = {"float": pa.float64(), "int": pa.int64(), "str": pa.string(), "json": pa.string()}
    kinds = _parameter_kinds(sweep)
    types = {}
    for c in row_columns(sweep):
        if c == "index":
            types[c] = pa.int64()
        elif c == "error":
            types[c] = pa.string()
        elif c.startswith("p."):
            types[c] = types_of[kinds[c[2:]]]
        else:
            types[c] = pa.float64()
    return types


def row_columns(sweep: Sweep) -> list[str]:
    """The columns of a sweep's rows, in order."""
    params = [f"p.{k}" for k in (*sweep.grid, *sweep.random)]
    keep = METRICS if sweep.metrics is None else tuple(m for m in METRICS if m in sweep.metrics)
    run = RUN_METRICS if sweep.metrics is None else tuple(m for m in RUN_METRICS if m in sweep.metrics)
    if sweep.isolation is not None:
        keep = (*keep, *ISOLATION_METRICS)
        run = (*run, "link")
    return ["index", *params, "error", *run, *(f"{o}.{m}" for o in sweep.observers for m in keep)]


def _observer_figures(est, flags, tau_true, win, after, tau_s, j, peak, dt) -> dict:
    a, stop, in_window = win
    rising = flags[a:stop + 1] & ~np.concatenate([[flags[a - 1] if a > 0 else False], flags[a:stop]])
    hits = np.flatnonzero(rising)          # a flag already up at the onset (a false alarm) does not detect it
    sign = 1.0 if peak >= 0 else -1.0
    half = np.flatnonzero(sign * est[a:stop + 1, j] >= 0.5 * abs(peak))
    err = (est - tau_true)[after]
    return {"detected": float(len(hits) > 0), "latency_s": float(hits[0] * dt) if len(hits) else math.nan,
            "false_alarm_s": float((flags & ~in_window & after).sum() * dt),
            "peak_ratio": float((np.abs(est[a:stop + 1]) / tau_s).max()),
            "half_s": float(half[0] * dt) if len(half) else math.nan,
            "rms_Nm": float(np.sqrt((err ** 2).mean())) if err.size else math.nan}


def observer_flags(sc, est: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
    """Whether any joint is flagged, per sample, for an observer's τ̂_d (steps × n) with static thresholds τ_s and the
    scenario's debounce, hysteresis and hold (the sweep's flag, with no dynamic term)."""
    pp = sc.protection
    flag = ProtectionParams(n=sc.robot.n, strategy=0, tau_s=tau_s, debounce=pp.debounce,
                            hysteresis=pp.hysteresis, hold=pp.hold).flag(sc.dt)
    zero = np.zeros_like(est)
    return flag_record(flag, est, zero, zero, zero).flags.any(axis=1)


def contact_interval(flags: np.ndarray, window: tuple[int, int]) -> tuple[int, int] | None:
    """(first, last + 1) sample of the first flagged interval that rises within the contact's window (a, stop), or
    ``None`` if no flag rises there (a flag already up at its start does not detect it): what isolation fits."""
    a, stop = window
    rising = np.flatnonzero(flags[a:stop + 1] & ~np.concatenate([[flags[a - 1] if a > 0 else False], flags[a:stop]]))
    if len(rising) == 0:
        return None
    h = a + int(rising[0])
    return h, (h + int(np.argmin(flags[h:])) if not flags[h:].all() else len(flags))


def _isolation_figures(isolator, S, est, flags, window, link: int) -> dict:
    """The contact isolated over the first flagged interval that rises in the contact's window, against the truth
    (:func:`nsmo.report.metrics.contact_errors`): resolved, link right, point error (m), peak force's relative error,
    angle (°), residual (σ), spread (m); NaN when no flag rose."""
    nan = dict.fromkeys(ISOLATION_METRICS, math.nan)
    span = contact_interval(flags, window) if link >= 0 else None
    if span is None:
        return nan
    h, end = span
    e = isolator.fit(S["y"][h:end], est[h:end])
    err = contact_errors(e, S, 0, h, link)
    return {"iso_resolved": float(e.resolved), "iso_link_ok": float(err["link_ok"]), "iso_residual": e.residual,
            "iso_spread_m": e.spread if np.isfinite(e.spread) else math.nan,
            "iso_point_err_m": err["point_m"], "iso_force_err": err["force"], "iso_angle_deg": err["angle_deg"]}


def evaluate_run(sweep: Sweep, thresholds: dict, index: int) -> dict:
    """Run ``index`` of the sweep: its row (module docstring). A run that fails keeps its parameters and its error
    (the exception's message) with NaN figures; it does not stop the sweep."""
    t0 = time.perf_counter()
    values = sweep.parameters(index)
    kinds = _parameter_kinds(sweep)
    row = {"index": index, **{f"p.{k}": _value(v, kinds[k]) for k, v in values.items()}, "error": ""}
    try:
        row.update(_figures(sweep, thresholds, values))
    except Exception as exc:             # noqa: BLE001 -- any failure of one draw is its row's, not the sweep's
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["wall_s"] = time.perf_counter() - t0
    return {c: row.get(c, math.nan) for c in row_columns(sweep)}


def _figures(sweep: Sweep, thresholds: dict, values: dict) -> dict:
    sc, factor = build_scenario(sweep, values)
    log = run_scenario(sc, protected=sweep.protected)
    S, dt = log.signals, sc.dt
    t = S["t"]
    after = t >= sweep.calibration["warmup"]
    window = event_windows(log)[0]
    row = {}
    if window is None:                  # no contact (a zero force, or an event after the run's end)
        a = stop = len(t) - 1
        in_window = np.zeros(len(t), dtype=bool)
        row.update(contact_s=0.0, peak_force_N=0.0, peak_joint_torque_Nm=0.0, joint=-1.0)
        j, peak = 0, 0.0
    else:
        a, b = window
        stop = min(b + int(round(EVENT_MARGIN_S / dt)), len(t) - 1)
        in_window = np.zeros(len(t), dtype=bool)
        in_window[a:stop + 1] = True
        env = S["tau_env"][a:b + 1]
        j = int(np.abs(env).max(axis=0).argmax())
        peak = float(env[np.abs(env[:, j]).argmax(), j])
        row.update(contact_s=float((b - a + 1) * dt), peak_force_N=float(S["force"][a:b + 1, 0].max()),
                   peak_joint_torque_Nm=abs(peak), joint=float(j))
    row["quiet_s"] = float((~in_window & after).sum() * dt)
    iso = sweep.isolation
    if iso is not None:
        surface = ContactSurface.capsules(sc.robot, iso["radius"], iso["spacing"])
        row["link"] = float(contact_link(sc.robot, sc.events[0])) if window is not None else -1.0
    for kind, est in _estimates(sweep, sc, log).items():
        tau_s = np.asarray(thresholds[kind]) * factor
        flags = observer_flags(sc, est, tau_s)
        figures = _observer_figures(est, flags, S["tau_d"], (a, stop, in_window), after, tau_s, j, peak, dt)
        if window is None:
            figures.update(detected=0.0, latency_s=math.nan, half_s=math.nan, peak_ratio=math.nan)
        if iso is not None:
            isolator = ContactIsolator(sc.robot, tau_s, surface, contact=iso["contact"], resolution=iso["resolution"])
            figures.update(_isolation_figures(isolator, S, est, flags, (a, stop), int(row["link"])))
        row.update({f"{kind}.{m}": v for m, v in figures.items()})
    return row
