"""The outputs of ``nsmo estimate``: a log's estimate written to a folder, whole or not at all.

* ``estimate.csv`` — header ``t, q_hat.<joint>..., v_hat.<joint>..., tau_d_hat.<joint>..., flag.<joint>...``;
* ``estimate.npz`` — the same signals (keys ``t``, ``q_hat``, ``v_hat``, ``tau_d_hat``, ``flags``,
  ``piece``, ``joint_names``) plus the log's ``q``, ``tau`` (and ``v``);
* ``summary.json`` — rate, duration, per-joint τ̂_d mean/std/max, flagged intervals, the gains;
* ``fig_tau_d_hat.png`` — τ̂_d per joint against ±τ_s, flagged intervals shaded;
  ``fig_velocity.png`` — q̂̇ against the logged velocity, when the log has one;
* ``replay.html`` — the recorded motion in meshcat, with the flags (optional).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._signal import intervals
from .folder import atomic_folder

__all__ = ["estimate_text", "write_estimate"]


def _csv(est, path: Path) -> None:
    names = est.joint_names
    header = ["t"] + [f"{k}.{j}" for k in ("q_hat", "v_hat", "tau_d_hat", "flag") for j in names]
    table = np.column_stack([est.t, est.q_hat, est.v_hat, est.tau_d_hat, est.flags.astype(float)])
    np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")


def _figures(est, out: Path, units) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n, t = len(est.joint_names), est.t
    tau_s = est.protection.tau_s
    paths = []

    def save(fig, axes, name, title):
        axes[0, 0].legend(fontsize=7, loc="upper right", ncol=2)
        fig.suptitle(title, fontsize=11)
        fig.supxlabel("t [s]")
        fig.tight_layout()
        paths.append(out / name)
        fig.savefig(paths[-1], dpi=90)
        plt.close(fig)

    fig, axes = plt.subplots(n, 1, figsize=(11, max(2.6, 1.8 * n)), sharex=True, squeeze=False)
    for i, name in enumerate(est.joint_names):
        a = axes[i, 0]
        for s, e in intervals(est.flags[:, i]):
            a.axvspan(t[s], t[e - 1], color="#f4a6a6", alpha=0.5, lw=0)
        a.plot(t, est.tau_d_hat[:, i], color="tab:red", lw=0.8, label="τ̂_d")
        if est.threshold is None or not est.protection.dynamic:
            for sgn in (-1, 1):
                a.axhline(sgn * tau_s[i], color="tab:purple", lw=0.8, ls=":", label="±τ_s" if sgn > 0 else None)
        else:                                                      # the dynamic band b(t) ± τ_s(t)
            for sgn in (-1, 1):
                a.plot(t, est.centre[:, i] + sgn * est.threshold[:, i], color="tab:purple", lw=0.7, ls=":",
                       label="b ± τ_s(t)" if sgn > 0 else None)
        a.set_ylabel(f"{name}\n[{units[i]['tau']}]", fontsize=8)
    save(fig, axes, "fig_tau_d_hat.png", "τ̂_d from the log; flagged intervals shaded")
    if est.v is not None:
        fig, axes = plt.subplots(n, 1, figsize=(11, max(2.6, 1.8 * n)), sharex=True, squeeze=False)
        for i, name in enumerate(est.joint_names):
            a = axes[i, 0]
            a.plot(t, est.v[:, i], color="k", lw=1.0, label="v (logged)")
            a.plot(t, est.v_hat[:, i], color="tab:red", lw=0.8, ls="--", label="v̂ (observer)")
            a.set_ylabel(f"{name}\n[{units[i]['v']}]", fontsize=8)
        save(fig, axes, "fig_velocity.png", "Estimated joint velocity against the logged one")
    return paths


def _replay(robot, est, path: Path) -> None:
    from .viz import Replay, write_replay_html

    write_replay_html(robot, Replay(est.t - est.t[0], est.q, flags=est.flags, tau_d_hat=est.tau_d_hat,
                                    title=f"{robot.name}: recorded motion, flags from nsmo estimate"), path)


def write_estimate(robot, est, out_dir: str | Path, *, html: bool = True) -> list[str]:
    """Write every output of ``est`` (a :class:`nsmo.detect.offline.LogEstimate`) into ``out_dir``; returns the file names."""
    with atomic_folder(out_dir) as tmp:
        _csv(est, tmp / "estimate.csv")
        arrays = dict(t=est.t, q_hat=est.q_hat, v_hat=est.v_hat, tau_d_hat=est.tau_d_hat, flags=est.flags,
                      piece=est.piece, joint_names=np.array(est.joint_names), q=est.q, tau=est.tau)
        if est.v is not None:
            arrays["v"] = est.v
        if est.threshold is not None:
            arrays["threshold"], arrays["centre"] = est.threshold, est.centre
        np.savez_compressed(tmp / "estimate.npz", **arrays)
        summary = {"robot": robot.name, **est.summary()}
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2))
        _figures(est, tmp, robot.units)
        if html:
            _replay(robot, est, tmp / "replay.html")
        names = sorted(p.name for p in tmp.iterdir())
    return names


def estimate_text(robot, summary: dict, source) -> str:
    """What ``nsmo estimate`` prints, from :meth:`~nsmo.detect.offline.LogEstimate.summary`: the log, the notes, the
    observer and thresholds, per joint the τ̂_d statistics and the time flagged, and the first 20 flagged intervals."""
    s, obs = summary, summary["observer"]
    lines = [f"{source}: {robot.name}, {s['pieces']} piece(s), {s['samples']} samples at {s['rate_hz']:.6g} Hz, "
             f"{s['duration_s']:.3f} s"]
    lines += [f"  {note}" for note in s["notes"]]
    how = f" ({obs['bandwidth_note']})" if obs["bandwidth_note"] else ""
    lines.append(f"observer '{obs['name']}', bandwidth {obs['bandwidth_rad_s']:.4g} rad/s{how}; thresholds "
                 f"tau_s = {s['tau_s']}")
    d = s["tau_d_hat"]
    for j, name in enumerate(s["joints"]):
        lines.append(f"  {name:24s} tau_d_hat mean {d['mean'][j]:+9.3f}  std {d['std'][j]:8.3f}  max |.| "
                     f"{d['max_abs'][j]:8.3f} {robot.units[j]['tau']}   flagged {s['flagged_s_per_joint'][j]:7.3f} s")
    intervals_ = s["flagged_intervals"]
    lines.append(f"{len(intervals_)} flagged interval(s)" + (":" if intervals_ else ""))
    for r in intervals_[:20]:
        lines.append(f"  {r['joint']:24s} {r['start']:10.3f} .. {r['end']:10.3f} s   peak |tau_d_hat| "
                     f"{r['peak_tau_d_hat']:.3f}")
    if len(intervals_) > 20:
        lines.append(f"  ... ({len(intervals_) - 20} more in summary.json)")
    return "\n".join(lines)
