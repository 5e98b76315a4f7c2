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
                       or model error), "peak_ratio_to_tau_s" (float),
                       "reaction": {"flag_s", "react_s", "rest_s" (from the contact's onset to the flag, to the
                                    first reacting command, to rest: every |q̇_i| below REST_SPEED for REST_HOLD;
                                    null if never), "stop_distance_m" (path of the contact point from the flag
                                    to rest, or to the window's end), "above_limit_s" (time the contact force
                                    stays above FORCE_LIMIT_N), "energy_J" (work the arm does on the
                                    obstacle over the contact, ∫ −τ_envᵀ q̇ dt)},
                       "contact": {the contact isolated from τ̂_d over the first flagged interval of the event's
                                   window (nsmo.detect.isolation.ContactEstimate.as_dict: resolved, reason, link,
                                   point, normal, local, force, torque, force_n, residual, spread_m, samples),
                                   "onset_s", "end_s" (the interval), "truth": {"link", "link_ok", "point_m",
                                   "force", "angle_deg"} (against the simulator's contact)} or null} ],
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

__all__ = ["EVENT_MARGIN_S", "FORCE_LIMIT_N", "REST_HOLD_S", "REST_SPEED", "WARMUP_S", "contact_errors", "event_windows",
           "reaction_metrics", "run_metrics", "scenario_metrics"]

WARMUP_S = 1.0        # flags in the first second (start-up, static friction) are not false alarms
EVENT_MARGIN_S = 0.5  # an event's window is [start, end + 0.5 s]
#: The contact force a reaction is measured against: ISO/TS 15066's permissible quasi-static force at the hand and
#: fingers (its Table A.2, 140 N; transient contact may be twice that), N.
FORCE_LIMIT_N = 140.0
#: At rest: every joint slower than REST_SPEED rad/s for REST_HOLD_S s on end.
REST_SPEED, REST_HOLD_S = 0.01, 0.02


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


def reaction_metrics(log, j: int, a: int, b: int, dt: float, point=None, force_limit: float = FORCE_LIMIT_N) -> dict:
    """The reaction's figures for event j whose contact spans samples a..b (module docstring, ``reaction``).

    Args:
        point: A function of rows of q (m x n) giving the event's contact point on the arm (m x 3), or ``None``
            (no stopping distance).
    """
    S = log.signals
    t, v = S["t"], S["v"]
    stop = min(b + int(round(EVENT_MARGIN_S / dt)), len(t) - 1)
    flagged = np.nonzero(S["flags"][a:stop + 1].any(axis=1))[0]
    reacting = np.nonzero(S["mode"][a:stop + 1] != 0)[0] if log.protected else []
    flag = a + int(flagged[0]) if len(flagged) else None
    rest = None
    if flag is not None:
        slow = np.abs(v[flag:]).max(axis=1) < REST_SPEED
        hold = max(1, int(round(REST_HOLD_S / dt)))
        run = np.convolve(slow, np.ones(hold, dtype=int), "valid") == hold if len(slow) >= hold else np.zeros(0, bool)
        rest = flag + int(np.argmax(run)) if run.any() else None
    distance = None
    if point is not None and flag is not None:
        P = point(S["q"][flag:(rest if rest is not None else stop) + 1])
        distance = float(np.linalg.norm(np.diff(P, axis=0), axis=1).sum()) if len(P) > 1 else 0.0
    F = S["force"][a:b + 1, j]
    power = -np.einsum("ij,ij->i", S["tau_env"][a:b + 1], v[a:b + 1])
    return {"flag_s": _time((flag - a) * dt) if flag is not None else None,
            "react_s": _time(reacting[0] * dt) if len(reacting) else None,
            "rest_s": _time((rest - a) * dt) if rest is not None else None,
            "stop_distance_m": distance, "above_limit_s": _time((F > force_limit).sum() * dt),
            "energy_J": float(power.sum() * dt)}


def contact_errors(estimate, S: dict, j: int, start: int, link: int) -> dict:
    """An isolated contact (a :class:`nsmo.detect.isolation.ContactEstimate` fitted from sample ``start`` on) against
    event j's truth in a run's signals (``contact_point``, ``contact_force``): ``link_ok`` (the link of joint
    ``link``), ``point_m`` (the distance at the estimate's peak sample, or at the true force's peak where the event no
    longer touches then), ``force`` (the peak force's relative error: estimated over true, minus 1) and ``angle_deg``
    (between the two forces); NaN where the estimate names no contact."""
    size = np.linalg.norm(S["contact_force"][:, j], axis=1)
    size = np.where(np.isfinite(size), size, -1.0)
    out = {"link_ok": bool(estimate.joint == link), "point_m": float("nan"), "force": float("nan"),
           "angle_deg": float("nan")}
    if estimate.joint < 0 or size.max() <= 0:
        return out
    at = start + estimate.peak
    if size[at] <= 0:
        at = int(np.argmax(size))
    truth, est = S["contact_force"][at, j], float(np.linalg.norm(estimate.force))
    cos = float(estimate.force @ truth) / max(est * float(np.linalg.norm(truth)), 1e-12)
    out.update(point_m=float(np.linalg.norm(estimate.point - S["contact_point"][at, j])),
               force=est / float(size.max()) - 1.0, angle_deg=float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))))
    return out


def _contact(isolator, S, j: int, h: int, link: int, flagged) -> dict:
    """The ``contact`` entry of an event detected at sample h (module docstring)."""
    end = h + int(np.argmin(flagged[h:])) if not flagged[h:].all() else len(flagged)
    e = isolator.fit(S["y"][h:end], S["tau_d_hat"][h:end])
    truth = contact_errors(e, S, j, h, link)
    truth = {"link": isolator.surface.link_names[link] if link >= 0 else None,
             **{k: (v if isinstance(v, bool) or np.isfinite(v) else None) for k, v in truth.items()}}
    return {**e.as_dict(), "onset_s": _time(S["t"][h]), "end_s": _time(S["t"][end - 1]), "truth": truth}


def run_metrics(log, tau_s: np.ndarray, dt: float, points=None, contacts=None) -> dict:
    """Metrics of one run (see the module docstring for the keys); ``points``, if given, one function per event
    for :func:`reaction_metrics` (its contact point from rows of q, or ``None``); ``contacts``, if given, a
    :class:`nsmo.detect.isolation.ContactIsolator` and each event's link (:func:`nsmo.sim.environment.contact_link`),
    to isolate each detected event's contact."""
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
                               peak_ratio_to_tau_s=0.0, reaction=None, contact=None))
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
            reaction=reaction_metrics(log, j, a, b, dt, None if points is None else points[j]),
            contact=(_contact(contacts[0], S, j, a + int(hits[0]), contacts[1][j], flagged)
                     if contacts is not None and detected and kind != "torque" else None),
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


def contact_points(scenario) -> list:
    """Per event of the scenario, a function from rows of q to its contact point on the (true) arm, or ``None``
    (a joint-torque event)."""
    from ..sim.environment import contact_point

    robot = scenario.true_robot
    return [None if e.kind == "torque" else (lambda q, e=e: contact_point(robot, e, q)) for e in scenario.events]


def scenario_contacts(scenario, tau_s: np.ndarray):
    """The isolator of a scenario's runs (the simulated arm's capsules, :func:`nsmo.sim.environment.contact_radius`,
    the scenario's ``contact``) and each event's link: :func:`run_metrics`'s ``contacts``."""
    from ..detect.isolation import ContactIsolator
    from ..model.surface import ContactSurface
    from ..sim.environment import contact_link, contact_radius

    robot = scenario.robot
    surface = ContactSurface.capsules(robot, contact_radius(scenario.events))
    return (ContactIsolator(robot, tau_s, surface, contact=scenario.protection.contact),
            [contact_link(robot, e) for e in scenario.events])


def scenario_metrics(scenario, protected_log, unprotected_log, tau_s: np.ndarray) -> dict:
    """The whole ``metrics.json`` for a protected and an unprotected run of the same scenario."""
    points = contact_points(scenario)
    contacts = scenario_contacts(scenario, tau_s) if any(e.kind != "torque" for e in scenario.events) else None
    runs = {
        "protected": run_metrics(protected_log, tau_s, scenario.dt, points, contacts),
        "unprotected": run_metrics(unprotected_log, tau_s, scenario.dt, points, contacts),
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
