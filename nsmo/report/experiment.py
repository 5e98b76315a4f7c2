"""The outputs of a scenario run twice (with and without protection, :func:`nsmo.sim.run_experiment`), in a folder.

Outputs, written atomically (into a temporary folder beside the target, then moved
in file by file, so an interrupted run leaves no half-written file):

* ``metrics.json`` — see :mod:`nsmo.report.metrics`;
* ``log.npz`` — every signal of Figs. 3–7 against time, both runs, keys
  ``protected/<signal>`` and ``unprotected/<signal>`` (signals listed in
  :class:`nsmo.sim.RunLog`), plus ``event_names``, ``event_kinds``, ``joint_names``;
* ``gains.json`` — the observer and controller gains of both runs (``ObserverGains.from_dict``
  reads them back, e.g. for ``nsmo estimate --gains``);
* ``scenario.toml`` — the scenario with every default made explicit (gains' design values, thresholds,
  frames, event parameters): ``nsmo run --scenario scenario.toml`` runs it again;
* ``log.csv`` (with ``csv=True``) — the protected run as a joint log a real arm would have
  recorded (:mod:`nsmo.io`): the encoder reading as q, the applied torque as tau, the
  plant's velocity as v;
* ``fig3_state.png`` … ``fig7_trajectory.png`` — the paper's figures.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..io import JointLog, write_csv
from ..sim.scenario import scenario_toml
from .folder import atomic_folder
from .metrics import scenario_metrics

__all__ = ["ball_radii", "experiment_metrics", "run_log", "scenario_listing", "summary_table", "write_experiment"]


def _write_npz(path: Path, protected, unprotected, joint_names) -> None:
    arrays = {}
    for tag, log in (("protected", protected), ("unprotected", unprotected)):
        for k, v in log.signals.items():
            arrays[f"{tag}/{k}"] = v
        arrays[f"{tag}/label"] = np.array([lab or "" for lab in log.labels])
    arrays["event_names"] = np.array(protected.event_names)
    arrays["event_kinds"] = np.array(protected.event_kinds)
    arrays["joint_names"] = np.array(joint_names)
    np.savez_compressed(path, **arrays)


def run_log(log, joint_names):
    """A run as the joint log a real arm would have recorded: encoder reading, applied torque, velocity."""
    S = log.signals
    return JointLog(S["t"], S["y"], joint_names, tau=S["u"], v=S["v"], source=f"nsmo run {log.scenario}")


def experiment_metrics(scenario, runs) -> dict:
    """The metrics of an :class:`~nsmo.sim.experiment.Experiment` (:func:`~nsmo.report.metrics.scenario_metrics`
    against the scenario's thresholds)."""
    return scenario_metrics(scenario, runs.protected, runs.unprotected, scenario.protection.tau_s)


def write_experiment(scenario, runs, out_dir: str | Path, *, metrics: dict | None = None, csv: bool = False,
                     replay: str | None = "replay.html", quiet: bool = True, figures: bool = True) -> dict:
    """Write the outputs of an :class:`~nsmo.sim.experiment.Experiment` into ``out_dir``, whole or not at all; returns
    the metrics (``metrics``, or :func:`experiment_metrics`).

    Args:
        scenario: The :class:`nsmo.sim.Scenario` that was run.
        runs: Its two runs (:func:`nsmo.sim.run_experiment`).
        out_dir: Folder for the outputs (an earlier nsmo output there is replaced whole).
        csv: Also write the protected run as ``log.csv`` (:func:`run_log`).
        replay: File name of the protected run's HTML replay in the folder, ``None`` for none.
        quiet: No progress line.
        figures: Draw Figs. 3–7.
    """
    from .plots import plot_all
    from .viz import run_replay, write_replay_html

    protected, unprotected = runs
    metrics = experiment_metrics(scenario, runs) if metrics is None else metrics
    robot = scenario.robot
    if not quiet:
        print("writing metrics, logs, figures" + (" and the replay" if replay else "") + " ...", file=sys.stderr,
              flush=True)
    with atomic_folder(out_dir) as tmp:
        (tmp / "metrics.json").write_text(json.dumps(metrics, indent=2))
        _write_npz(tmp / "log.npz", protected, unprotected, robot.joint_names)
        gains = {"observer": scenario.observer.to_dict(), "controller": scenario.controller.to_dict()}
        (tmp / "gains.json").write_text(json.dumps(gains, indent=1))
        if scenario.resolved is not None:
            (tmp / "scenario.toml").write_text(scenario_toml(scenario))
        if csv:
            write_csv(run_log(protected, robot.joint_names), tmp / "log.csv")
        if figures:
            plot_all(protected, unprotected, metrics, tmp, robot.joint_names, robot.units,
                     limits=(robot.q_min, robot.q_max))
        if replay:
            write_replay_html(robot, run_replay(protected, metrics), tmp / replay, ball_radii=ball_radii(scenario))
    return metrics


def scenario_listing(show: str | None = None) -> str:
    """``nsmo scenarios``: one line per bundled scenario (name, robot, duration, description), or with ``show`` that
    scenario's file (to copy, edit and run with ``--scenario FILE``)."""
    from ..errors import UnknownNameError
    from ..sim import bundled_scenarios, load_scenario

    bundled = bundled_scenarios()
    if show:
        if show not in bundled:
            raise UnknownNameError("scenario", show, list(bundled))
        return bundled[show].read_text()
    lines = []
    for name, path in bundled.items():
        sc = load_scenario(path)
        lines.append(f"{name:18s} {sc.robot.name:12s} {sc.duration:5g} s  {sc.description}")
    return "\n".join(lines) + "\n"


def ball_radii(scenario) -> list:
    """The radii of the scenario's balls, in event order (what a replay draws them with)."""
    return [e.radius for e in scenario.events if e.kind == "ball"]


def summary_table(metrics: dict) -> str:
    """A plain-text table of the events and the run-level figures of both runs."""
    P, U = metrics["runs"]["protected"], metrics["runs"]["unprotected"]
    lines = [f"scenario {metrics['scenario']} on {metrics['robot']}, {metrics['duration']:g} s, "
             f"tau_s = {metrics['tau_s']} N m", ""]
    w = max([16] + [len(e["name"]) for e in P["events"]])
    hdr = f"{'event':{w}s} {'kind':6s} {'onset s':>8s} {'detected':>8s} {'latency ms':>10s} {'label':14s} " \
          f"{'peak unprot.':>12s} {'peak prot.':>11s} {'ratio':>6s}"
    lines += [hdr, "-" * len(hdr)]
    for ep, eu in zip(P["events"], U["events"]):
        unit = "N m" if ep["kind"] == "torque" else "N"
        lat = "-" if ep["latency_s"] is None else f"{ep['latency_s'] * 1e3:.0f}"
        ratio = "-" if not eu["peak_force_N"] else f"{ep['peak_force_N'] / eu['peak_force_N']:.2f}"
        onset = "-" if ep["start"] is None else f"{ep['start']:.3f}"
        lines.append(f"{ep['name']:{w}s} {ep['kind']:6s} {onset:>8s} {str(ep['detected']):>8s} {lat:>10s} "
                     f"{(ep['label'] or '-'):14s} {eu['peak_force_N']:9.2f} {unit:3s}{ep['peak_force_N']:8.2f} {unit:3s}"
                     f"{ratio:>6s}")
    missed = [(ep, eu) for ep, eu in zip(P["events"], U["events"]) if not ep["detected"]]
    for ep, eu in missed:             # why: an event below τ_s cannot raise the flag, whatever the observer does
        ratio = eu["peak_ratio_to_tau_s"]
        why = (f"its largest joint torque was {ratio:.3g} times tau_s (at most "
               f"{max(eu['peak_joint_torque_Nm']):.3g} N m): below the thresholds, so no flag could rise; lower tau_s "
               "(nsmo calibrate sizes it) or strengthen the event" if ratio < 1 else
               f"its largest joint torque was {ratio:.3g} times tau_s, but the estimate did not stay above tau_s "
               "long enough (debounce) or the event was too short for the observer's bandwidth")
        lines.append(f"not detected: {ep['name']}: {why}")
    lines.append("")
    for tag, r in (("protected", P), ("unprotected", U)):
        tr = "-" if r["tracking_rms_weak"] is None else str(np.round(r["tracking_rms_weak"], 4).tolist())
        lines.append(f"{tag:12s} false alarms {r['false_alarm_s']:.3f} s   rms tau_d err "
                     f"{np.round(r['rms']['tau_d'], 3).tolist()} N m   rms v err {np.round(r['rms']['v'], 4).tolist()} rad/s"
                     f"   tracking rms (weak) {tr} rad   real-time factor {r['realtime_factor']:.1f}")
    return "\n".join(lines)
