"""Metrics of a scenario run: detection per event, false alarms, estimation and tracking errors.

The schema of ``metrics.json`` (documented in docs/scenarios.md)::

    {
      "scenario": str, "robot": str, "dt": float, "duration": float,
      "runs": {
        "protected" | "unprotected": {
          "events": [ {"name", "kind" ("rope"|"ball"|"torque"), "start", "end",
                       "detected" (bool), "latency_s" (float|null), "label" (str|null),
                       "peak_force_N" (float; N m for torque events),
                       "peak_joint_torque_Nm" (list: the events' own joint torque, without friction
                       or model error), "peak_ratio_to_tau_s" (float)} ],
          "false_alarm_s": float,
          "rms": {"q": [..], "v": [..], "tau_d": [..]},
          "tracking_rms_weak": [..],
          "rejected_readings": int (encoder readings the observer's gate rejected: sensor glitches),
          "realtime_factor": float
        }
      },
      "comparison": {"<event name>": {"peak_force_protected_N", "peak_force_unprotected_N", "ratio"}},
      "plant": {...}   (only with a [plant] table: how the simulated plant differs from the model),
      "provenance": {"scenario_file", "resolved_scenario", "robot_source", "observer", "controller", "versions": {nsmo, pin, numpy, ...}}
    }
"""

from __future__ import annotations

import numpy as np

__all__ = ["EVENT_MARGIN_S", "WARMUP_S", "event_windows", "run_metrics", "scenario_metrics"]

WARMUP_S = 1.0        # flags in the first second (start-up, static friction) are not false alarms
EVENT_MARGIN_S = 0.5  # an event's window is [start, end + 0.5 s]


def _time(x) -> float:
    """A sample time as it means: rounded to the nanosecond (1.5010000000000001 s is 1.501 s)."""
    return round(float(x), 9)


def event_windows(log):
    """Actual contact windows per event: (first, last) sample with a non-zero force, or ``None``."""
    F = log.signals["force"]
    out = []
    for j in range(F.shape[1]):
        idx = np.nonzero(F[:, j] > 0)[0]
        out.append(None if len(idx) == 0 else (int(idx[0]), int(idx[-1])))
    return out


def run_metrics(log, tau_s: np.ndarray, dt: float) -> dict:
    """Metrics of one run (see the module docstring for the keys)."""
    S = log.signals
    t = S["t"]
    flagged = S["flags"].any(axis=1)
    margin = int(round(EVENT_MARGIN_S / dt))
    windows = event_windows(log)
    in_window = np.zeros(len(t), dtype=bool)
    events = []
    for j, (name, kind) in enumerate(zip(log.event_names, log.event_kinds)):
        w = windows[j]
        if w is None:
            events.append(dict(name=name, kind=kind, start=None, end=None, detected=False, latency_s=None,
                               label=None, peak_force_N=0.0, peak_joint_torque_Nm=[0.0] * S["q"].shape[1],
                               peak_ratio_to_tau_s=0.0))
            continue
        a, b = w
        stop = min(b + margin, len(t) - 1)
        in_window[a:stop + 1] = True
        hits = np.nonzero(flagged[a:stop + 1])[0]
        detected = len(hits) > 0
        label = None
        if detected:
            label = next((log.labels[a + i] for i in hits if log.labels[a + i] is not None), None)
        peak_tau = np.abs(S["tau_env"][a:b + 1]).max(axis=0)
        events.append(dict(
            name=name, kind=kind, start=_time(t[a]), end=_time(t[b]), detected=bool(detected),
            latency_s=_time(hits[0] * dt) if detected else None, label=label,
            peak_force_N=float(S["force"][a:b + 1, j].max()),
            peak_joint_torque_Nm=peak_tau.round(4).tolist(),
            peak_ratio_to_tau_s=float((peak_tau / tau_s).max()),
        ))
    false = flagged & ~in_window & (t >= WARMUP_S)
    quiet = ~flagged & (S["mode"] == 0)
    err = S["q_ref"] - S["q"]
    return {
        "events": events,
        "false_alarm_s": float(false.sum() * dt),
        "rms": {
            "q": np.sqrt(((S["q_hat"] - S["q"]) ** 2).mean(axis=0)).tolist(),
            "v": np.sqrt(((S["v_hat"] - S["v"]) ** 2).mean(axis=0)).tolist(),
            "tau_d": np.sqrt(((S["tau_d_hat"] - S["tau_d"]) ** 2).mean(axis=0)).tolist(),
        },
        "tracking_rms_weak": np.sqrt((err[quiet] ** 2).mean(axis=0)).tolist() if quiet.any() else None,
        "flagged_s": float(flagged.sum() * dt),
        "rejected_readings": int(S["rejected"].sum()) if "rejected" in S else 0,
        "realtime_factor": float(t[-1] / log.wall_time_s) if log.wall_time_s > 0 else None,
    }


def scenario_metrics(scenario, protected_log, unprotected_log, tau_s: np.ndarray) -> dict:
    """The whole ``metrics.json`` for a protected and an unprotected run of the same scenario."""
    runs = {
        "protected": run_metrics(protected_log, tau_s, scenario.dt),
        "unprotected": run_metrics(unprotected_log, tau_s, scenario.dt),
    }
    comparison = {}
    for ep, eu in zip(runs["protected"]["events"], runs["unprotected"]["events"]):
        fu = eu["peak_force_N"]
        comparison[ep["name"]] = {
            "kind": ep["kind"],
            "peak_force_protected_N": ep["peak_force_N"],
            "peak_force_unprotected_N": fu,
            "ratio": ep["peak_force_N"] / fu if fu > 0 else None,
        }
    out = {
        "scenario": scenario.name,
        "robot": scenario.robot.name,
        "dt": scenario.dt,
        "duration": scenario.duration,
        "tau_s": np.asarray(tau_s).tolist(),
        "runs": runs,
        "comparison": comparison,
    }
    if getattr(scenario, "plant", None):
        out["plant"] = scenario.plant          # how the simulated plant differs from the model
    from .folder import versions

    out["provenance"] = {"scenario_file": str(scenario.source), "resolved_scenario": "scenario.toml",
                         "robot_source": str(scenario.robot.source),
                         "observer": scenario.observer.name, "controller": scenario.controller.name,
                         "versions": versions()}
    return out
