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
from ._figure import LABEL, LEGEND, save, subplots
from .folder import atomic_folder

__all__ = ["estimate_text", "write_estimate"]


def _csv(est, path: Path) -> None:
    names = est.joint_names
    header = ["t"] + [f"{k}.{j}" for k in ("q_hat", "v_hat", "tau_d_hat", "flag") for j in names]
    table = np.column_stack([est.t, est.q_hat, est.v_hat, est.tau_d_hat, est.flags.astype(float)])
    np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")


def _band(est, i: int):
    """The flag's band on joint ``i``: (lower, upper) arrays over the log."""
    if est.threshold is None or not est.protection.dynamic:
        tau_s = est.protection.tau_s[i]
        return np.full_like(est.t, -tau_s), np.full_like(est.t, tau_s)
    return est.centre[:, i] - est.threshold[:, i], est.centre[:, i] + est.threshold[:, i]


def _fig_tau_d_hat(est, path: Path, units) -> None:
    """τ̂_d per joint against its band, flagged intervals shaded; on the right the same zoomed on the band (a band
    of 0.02 N m disappears beside 3 N m peaks)."""
    n, t = len(est.joint_names), est.t
    dynamic = est.threshold is not None and est.protection.dynamic
    fig, axes = subplots(n, 2, height=1.9, gridspec_kw={"width_ratios": [3, 2]})
    for i, name in enumerate(est.joint_names):
        lo, hi = _band(est, i)
        for a in axes[i]:
            for s, e in intervals(est.flags[:, i]):
                a.axvspan(t[s], t[e - 1], color="#f4a6a6", alpha=0.5, lw=0)
            a.plot(t, est.tau_d_hat[:, i], color="tab:red", lw=0.8, label="τ̂_d")
            a.plot(t, hi, color="tab:purple", lw=0.8, ls=":", label="b ± τ_s(t)" if dynamic else "±τ_s")
            a.plot(t, lo, color="tab:purple", lw=0.8, ls=":")
        mid, half = 0.5 * (np.max(hi) + np.min(lo)), 0.5 * (np.max(hi) - np.min(lo))
        axes[i, 1].set_ylim(mid - 2.5 * half, mid + 2.5 * half)
        axes[i, 0].set_ylabel(f"{name}\n[{units[i]['tau']}]", fontsize=LABEL)
    axes[0, 1].set_title("zoomed on the band", fontsize=LABEL)
    axes[0, 0].legend(fontsize=LEGEND, loc="upper right", ncol=2)
    save(fig, path, "τ̂_d from the log; flagged intervals shaded")


def _fig_velocity(est, path: Path, units) -> None:
    fig, axes = subplots(len(est.joint_names), 1, height=1.8)
    for i, name in enumerate(est.joint_names):
        a = axes[i, 0]
        a.plot(est.t, est.v[:, i], color="k", lw=1.0, label="v (logged)")
        a.plot(est.t, est.v_hat[:, i], color="tab:red", lw=0.8, ls="--", label="v̂ (observer)")
        a.set_ylabel(f"{name}\n[{units[i]['v']}]", fontsize=LABEL)
    axes[0, 0].legend(fontsize=LEGEND, loc="upper right", ncol=2)
    save(fig, path, "Estimated joint velocity against the logged one")


def _figures(est, out: Path, units) -> None:
    _fig_tau_d_hat(est, out / "fig_tau_d_hat.png", units)
    if est.v is not None:
        _fig_velocity(est, out / "fig_velocity.png", units)


def _replay(robot, est, path: Path) -> None:
    from .viz import Replay, isolated_contacts, write_replay_html

    t = est.t - est.t[0]
    write_replay_html(robot, Replay(t, est.q, flags=est.flags, tau_d_hat=est.tau_d_hat,
                                    title=f"{robot.name}: recorded motion, flags from nsmo estimate",
                                    isolated=isolated_contacts(t, est.contacts or ())), path)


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


def contact_line(c: dict) -> str:
    """One isolated contact (:meth:`nsmo.detect.isolation.ContactEstimate.as_dict`) as text: link, point, force."""
    if c["point"] is None or not c["force_n"]:
        return f"no contact: {c['reason']}"
    direction = np.round(np.array(c["force"]) / c["force_n"], 2).tolist()
    text = (f"{c['link']} at {np.round(c['point'], 3).tolist()} m, {c['force_n']:.1f} N along {direction}, "
            f"residual {c['residual']:.2f} sigma")
    return text if c["resolved"] else f"{text}; unresolved: {c['reason']}"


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
    lines.append(f"{len(intervals_)} flagged interval(s)" + (", times from the log's start:" if intervals_ else ""))
    stamped = bool(intervals_) and abs(intervals_[0]["start"] - intervals_[0]["start_rel"]) > 1e-9
    for r in intervals_[:20]:                   # from the log's start; the stamps too when they differ (a bag's)
        stamps = f"   (stamps {r['start']:.3f} .. {r['end']:.3f})" if stamped else ""
        lines.append(f"  {r['joint']:24s} {r['start_rel']:10.3f} .. {r['end_rel']:10.3f} s   peak |tau_d_hat| "
                     f"{r['peak_tau_d_hat']:.3f}{stamps}")
    if len(intervals_) > 20:
        lines.append(f"  ... ({len(intervals_) - 20} more in summary.json)")
    if s.get("contacts"):
        lines.append("contact isolated per flagged interval (any joint; nsmo.detect.isolation):")
        for c in s["contacts"][:20]:
            lines.append(f"  {c['start_rel']:10.3f} .. {c['end_rel']:10.3f} s   {contact_line(c)}")
        if len(s["contacts"]) > 20:
            lines.append(f"  ... ({len(s['contacts']) - 20} more in summary.json)")
    return "\n".join(lines)
