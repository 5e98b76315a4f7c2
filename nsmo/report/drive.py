"""The outputs of ``nsmo drive``: what a live run recorded, its figures and its metrics, in one folder.

Written whole or not at all (:func:`nsmo.report.folder.atomic_folder`):

* ``log.csv`` — the run as a joint log in nsmo's CSV format (``t, q.<joint>, tau.<joint>, v.<joint>``: the
  positions read, the torque sent — above gravity for an arm that carries its weight — and the arm's measured
  velocity), which ``nsmo identify``, ``nsmo calibrate`` and ``nsmo estimate`` read;
* ``drive.npz`` — every recorded signal (the target, the estimate, the flags, the modes, the periods, the loop's
  own time per period and the arm's write call's);
* ``metrics.json`` — :func:`drive_metrics`; ``gains.json`` — the observer's gains; ``inputs.json`` — what was asked
  (address, model, target, duration, thresholds), so the folder says how to run it again;
* ``fig_tracking.png``, ``fig_tau_d_hat.png``, ``fig_periods.png`` and ``replay.html``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._signal import intervals
from .._toml import plain
from ..control import MODES
from ..io import JointLog, write_csv
from ._figure import LABEL, LEGEND, save, subplots
from .folder import atomic_folder

__all__ = ["drive_metrics", "drive_text", "write_drive"]

_ROBOT_CLOCK = "t [s] (the robot's clock)"
#: libfranka's command success rate is the share of the last 100 commands that arrived in time: before that many
#: were sent it counts the ones not sent yet as lost, so its statistics start after them.
SUCCESS_WINDOW = 100


def drive_metrics(log) -> dict:
    """The figures of a :class:`~nsmo.live.loop.DriveLog`: periods on the robot's clock (median, 99th percentile, late
    states and missed periods), the loop's own time per period and the arm's ``write`` call's, the arm's command
    success rate (the last, and the mean and lowest once its window of :data:`SUCCESS_WINDOW` commands has filled),
    tracking RMS while tracking, the flagged intervals, the reaction's actions and why the run stopped."""
    dts = np.diff(log.t)
    us, ws = log.loop_s * 1e6, log.write_s * 1e6
    sr = log.success_rate[np.isfinite(log.success_rate)]
    full = sr[SUCCESS_WINDOW:] if sr.size > SUCCESS_WINDOW else sr[-1:]
    track = log.mode == 0
    err = (log.q - log.q_d)[track]
    flagged = []
    for j, name in enumerate(log.joint_names):
        for a, b in intervals(log.flags[:, j]):
            flagged.append({"joint": name, "start": float(log.t[a]), "end": float(log.t[b - 1]),
                            "peak_tau_d_hat": float(np.abs(log.tau_d_hat[a:b, j]).max())})
    changes = np.flatnonzero(np.diff(log.mode.astype(np.int64))) + 1
    return {
        "address": log.address, "model": log.model, "joints": list(log.joint_names), "states": int(len(log.t)),
        "duration_s": float(log.t[-1]) if len(log.t) else 0.0, "stop_reason": log.stop_reason,
        "compensates_gravity": log.compensates_gravity, "startup_s": log.startup_s,
        "periods": {"nominal_s": log.dt,
                    "median_s": float(np.median(dts)) if dts.size else None,
                    "p99_s": float(np.percentile(dts, 99)) if dts.size else None,
                    "late_states": int(np.count_nonzero(log.periods > 1)),
                    "missed_periods": int((log.periods - 1).sum())},
        "loop_us": {"median": float(np.median(us)), "p99": float(np.percentile(us, 99)), "max": float(us.max())},
        "write_us": {"median": float(np.median(ws)), "p99": float(np.percentile(ws, 99)), "max": float(ws.max())},
        "command_success_rate": {"last": float(sr[-1]), "mean": float(full.mean()), "min": float(full.min())}
        if sr.size else None,
        "tracking_rms": np.sqrt((err**2).mean(axis=0)).tolist() if err.size else None,
        "tau_d_hat_max_abs": np.abs(log.tau_d_hat).max(axis=0).tolist(),
        "flagged_s": float(np.count_nonzero(log.flags.any(axis=1)) * log.dt),
        "flagged_intervals": sorted(flagged, key=lambda r: (r["start"], r["joint"])),
        "reaction": [{"t": float(log.t[i]), "mode": MODES[int(log.mode[i])]} for i in changes],
    }


def drive_text(m: dict) -> str:
    """What ``nsmo drive`` prints: the run, its periods, tracking and flags."""
    p, lo = m["periods"], m["loop_us"]
    sr = m["command_success_rate"]
    lines = [f"{m['address']}: {m['states']} states, {m['duration_s']:.3f} s on the robot's clock; stopped: "
             f"{m['stop_reason']}",
             f"  periods: median {p['median_s'] * 1e3:.3f} ms, 99th percentile {p['p99_s'] * 1e3:.3f} ms, "
             f"{p['late_states']} late states, {p['missed_periods']} missed periods"
             + (f"; command success rate {sr['mean']:.3f} on average (lowest {sr['min']:.3f}, last {sr['last']:.3f})"
                if sr else ""),
             f"  the loop's own time per period: median {lo['median']:.0f} us, 99th percentile {lo['p99']:.0f} us; "
             f"the arm's write: median {m['write_us']['median']:.0f} us",
             "  tracking RMS " + ("-" if m["tracking_rms"] is None else str(np.round(m["tracking_rms"], 5).tolist()))
             + f" rad; flagged {m['flagged_s']:.3f} s in {len(m['flagged_intervals'])} interval(s)"]
    for r in m["flagged_intervals"][:10]:
        lines.append(f"    {r['joint']:16s} {r['start']:8.3f} .. {r['end']:8.3f} s  peak |tau_d_hat| "
                     f"{r['peak_tau_d_hat']:.3f}")
    return "\n".join(lines)


def _joint_figure(log, path: Path, title: str, unit: str, units, draw) -> None:
    """One axis per joint, ``draw(axis, joint)`` on each, saved to ``path``."""
    fig, axes = subplots(len(log.joint_names), 1, height=1.7)
    for i, jn in enumerate(log.joint_names):
        draw(axes[i, 0], i)
        axes[i, 0].set_ylabel(f"{jn}\n[{units[i][unit]}]", fontsize=LABEL)
    axes[0, 0].legend(fontsize=LEGEND, loc="upper right")
    save(fig, path, title, _ROBOT_CLOCK)


def _figures(log, out: Path, units) -> None:
    t = log.t

    def tracking(a, i):
        a.plot(t, log.q_d[:, i], color="tab:blue", lw=1.0, label="q_d")
        a.plot(t, log.q[:, i], color="k", lw=0.8, label="q")

    def disturbance(a, i):
        for s, e in intervals(log.flags[:, i]):
            a.axvspan(t[s], t[e - 1], color="#f4a6a6", alpha=0.5, lw=0)
        a.plot(t, log.tau_d_hat[:, i], color="tab:red", lw=0.8, label="τ̂_d")

    _joint_figure(log, out / "fig_tracking.png", "Tracking: q against the target q_d", "q", units, tracking)
    _joint_figure(log, out / "fig_tau_d_hat.png", "τ̂_d, flagged intervals shaded", "tau", units, disturbance)
    fig, axes = subplots(2, 1, height=2.4)
    axes[0, 0].plot(t, log.loop_s * 1e6, color="k", lw=0.5)
    axes[0, 0].set_ylabel("loop's own time\n[us]", fontsize=LABEL)
    axes[1, 0].step(t, log.periods, where="post", color="tab:red", lw=0.8)
    axes[1, 0].set_ylabel("periods since\nthe last state", fontsize=LABEL)
    save(fig, out / "fig_periods.png", "Timing: the loop's time per period, and late states", _ROBOT_CLOCK)


def write_drive(out_dir, log, robot, inputs: dict, *, html: bool = True) -> dict:
    """Write the folder of the module docstring for ``log`` (a :class:`~nsmo.live.loop.DriveLog` on ``robot``);
    ``inputs`` is what was asked (recorded in ``inputs.json``). Returns the metrics."""
    from .viz import Replay, write_replay_html

    metrics = drive_metrics(log)
    with atomic_folder(out_dir) as tmp:
        write_csv(JointLog(log.t, log.q, log.joint_names, tau=log.tau, v=log.dq, source=f"nsmo drive {log.address}"),
                  tmp / "log.csv")
        np.savez_compressed(tmp / "drive.npz", t=log.t, periods=log.periods, q=log.q, dq=log.dq, tau=log.tau,
                            q_d=log.q_d, v_d=log.v_d, q_hat=log.q_hat, v_hat=log.v_hat, tau_d_hat=log.tau_d_hat,
                            flags=log.flags, mode=log.mode, loop_s=log.loop_s, write_s=log.write_s, success_rate=log.success_rate,
                            joint_names=np.array(log.joint_names), t_start=log.t_start)
        (tmp / "metrics.json").write_text(json.dumps(metrics, indent=2))
        (tmp / "gains.json").write_text(json.dumps({"observer": log.gains.to_dict()}, indent=1))
        (tmp / "inputs.json").write_text(json.dumps({**inputs, "protection": plain(log.protection.table())},
                                                    indent=2))
        if len(log.t) > 1:
            _figures(log, tmp, robot.units)
            if html:
                write_replay_html(robot, Replay(log.t, log.q, log.q_d, log.flags, log.tau_d_hat,
                                                title=f"{robot.name}: nsmo drive {log.address}"), tmp / "replay.html")
    return metrics

