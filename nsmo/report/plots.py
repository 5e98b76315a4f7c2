"""The paper's Figs. 3–7 from a protected and an unprotected run (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["FIGURES", "fig3_state", "fig4_disturbance", "fig5_flags", "fig6_control", "fig7_trajectory", "plot_all"]

FIGURES = ("fig3_state.png", "fig4_disturbance.png", "fig5_flags.png", "fig6_control.png", "fig7_trajectory.png")
_EVENT_COLORS = {"rope": "#f4c27a", "ball": "#9ecae1", "torque": "#c7e9c0"}


def _shade(ax, windows):
    for (a, b, kind) in windows:
        ax.axvspan(a, b, color=_EVENT_COLORS.get(kind, "#dddddd"), alpha=0.45, lw=0)


def _event_key(ax, windows) -> None:
    """A key for the shading colours of the events that happened (upper left, outside the curves' legend)."""
    from matplotlib.legend import Legend
    from matplotlib.patches import Patch

    kinds = sorted({k for _, _, k in windows})
    if kinds:                      # a second legend beside the curves' one (ax.legend would replace it)
        patches = [Patch(color=_EVENT_COLORS.get(k, "#dddddd"), alpha=0.45) for k in kinds]
        ax.add_artist(Legend(ax, patches, [f"{k} event" for k in kinds], fontsize=8, loc="upper left", framealpha=0.8))


def _limits(ax, lo: float, hi: float, data: np.ndarray, unit: str) -> None:
    """The joint's position limits as dashed lines where they are near the curves; else named in a corner (so a
    wide range does not flatten a small motion)."""
    finite = [x for x in (lo, hi) if np.isfinite(x)]
    if not finite:
        return
    dmin, dmax = float(np.nanmin(data)), float(np.nanmax(data))
    span = max(dmax - dmin, 1e-6)
    near = [x for x in finite if dmin - 1.0 * span <= x <= dmax + 1.0 * span]
    for x in near:
        ax.axhline(x, color="0.35", lw=0.9, ls="--")
    if len(near) < len(finite):
        ax.text(0.995, 0.04, f"limits [{lo:.3g}, {hi:.3g}] {unit}", transform=ax.transAxes, ha="right", fontsize=7,
                color="0.35")


def _windows(metrics_run):
    return [(e["start"], e["end"] + 0.02, e["kind"]) for e in metrics_run["events"] if e["start"] is not None]


def _fig(n, ncols=1, height=1.9):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(n, ncols, figsize=(11, max(2.6, height * n)), sharex=True, squeeze=False)
    return fig, axes


def _save(fig, path: Path, title: str) -> Path:
    import matplotlib.pyplot as plt

    fig.suptitle(title, fontsize=11)
    fig.supxlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def fig3_state(P, win, joint_names, units, limits=None):
    """Fig. 3: the state x = (q, q̇) and its estimate x̂, per joint (protected run ``P``, its signals)."""
    n = P["q"].shape[1]
    fig, ax = _fig(n, 2)
    for i in range(n):
        for c, (key, unit) in enumerate((("q", units[i]["q"]), ("v", units[i]["v"]))):
            a = ax[i, c]
            _shade(a, win)
            a.plot(P["t"], P[key][:, i], color="k", lw=1.0, label=f"{key} (true)")
            a.plot(P["t"], P[key + "_hat"][:, i], color="tab:red", lw=0.8, ls="--", label=f"{key} estimate")
            a.set_ylabel(f"{joint_names[i]}\n{key} [{unit}]", fontsize=8)
            if key == "q" and limits is not None:
                _limits(a, limits[0][i], limits[1][i], P["q"][:, i], unit)
    ax[0, 0].legend(fontsize=8, loc="upper right")
    ax[0, 1].legend(fontsize=8, loc="upper right")
    _event_key(ax[0, 0], win)
    return fig


def fig4_disturbance(P, U, win, joint_names, units):
    """Fig. 4: the disturbance τ_d (both runs) and its reconstruction τ̂_d (protected run)."""
    n = P["q"].shape[1]
    fig, ax = _fig(n)
    for i in range(n):
        a = ax[i, 0]
        _shade(a, win)
        a.plot(U["t"], U["tau_d"][:, i], color="0.6", lw=0.8, label="τ_d, unprotected run")
        a.plot(P["t"], P["tau_d"][:, i], color="k", lw=1.0, label="τ_d (true), protected run")
        a.plot(P["t"], P["tau_d_hat"][:, i], color="tab:red", lw=0.8, label="τ̂_d (estimate)")
        a.set_ylabel(f"{joint_names[i]}\n[{units[i]['tau']}]", fontsize=8)
    ax[0, 0].legend(fontsize=8, loc="upper right", ncol=3)
    _event_key(ax[0, 0], win)
    return fig


def fig5_flags(P, U, win, joint_names, units, tau_s):
    """Fig. 5: τ̂_d against ±τ_s, and the strong-disturbance flags of both runs."""
    n, t = P["q"].shape[1], P["t"]
    fig, ax = _fig(2 * n, height=1.3)
    for i in range(n):
        a = ax[2 * i, 0]
        _shade(a, win)
        a.plot(t, P["tau_d_hat"][:, i], color="tab:red", lw=0.8, label="τ̂_d")
        for s in (-1, 1):
            a.axhline(s * tau_s[i], color="tab:purple", lw=0.8, ls=":")
        a.set_ylabel(f"{joint_names[i]}\nτ̂_d [{units[i]['tau']}]", fontsize=8)
        b = ax[2 * i + 1, 0]
        _shade(b, win)
        b.step(t, P["flags"][:, i].astype(float), where="post", color="tab:red", lw=1.0, label="flag, protected")
        b.step(t, U["flags"][:, i].astype(float) * 0.9, where="post", color="0.5", lw=0.8, label="flag, unprotected (×0.9)")
        b.set_ylim(-0.1, 1.15)
        b.set_ylabel("flag", fontsize=8)
    ax[1, 0].legend(fontsize=8, loc="upper right", ncol=2)
    _event_key(ax[0, 0], win)
    return fig


def fig6_control(P, U, win, joint_names, units):
    """Fig. 6: the control input u of both runs and the bounds ±u_δ of eq. (36)."""
    n, t = P["q"].shape[1], P["t"]
    fig, ax = _fig(n)
    for i in range(n):
        a = ax[i, 0]
        _shade(a, win)
        a.plot(t, U["u"][:, i], color="0.6", lw=0.8, label="u, unprotected")
        a.plot(t, P["u"][:, i], color="k", lw=1.0, label="u, protected")
        b = np.where(np.isfinite(P["u_bound"][:, i]), P["u_bound"][:, i], np.nan)
        a.plot(t, b, color="tab:purple", lw=0.8, ls="--", label="± u_δ (eq. 36)")
        a.plot(t, -b, color="tab:purple", lw=0.8, ls="--")
        # The range shows the torques (but not a start-up spike) and the bounds where they act.
        fb = b[np.isfinite(b)]
        lim = max(np.percentile(np.abs(U["u"][:, i]), 99.5), np.percentile(np.abs(P["u"][:, i]), 99.5),
                  np.percentile(fb, 90) if fb.size else 0.0) * 1.3 + 1e-3
        a.set_ylim(-lim, lim)
        a.set_ylabel(f"{joint_names[i]}\n[{units[i]['tau']}]", fontsize=8)
    ax[0, 0].legend(fontsize=8, loc="upper right", ncol=3)
    _event_key(ax[0, 0], win)
    return fig


def fig7_trajectory(P, U, win, joint_names, units, limits=None):
    """Fig. 7: the desired trajectory q_d, the modified one q̃_d (eq. 38) and the motion of both runs."""
    n, t = P["q"].shape[1], P["t"]
    fig, ax = _fig(n)
    for i in range(n):
        a = ax[i, 0]
        _shade(a, win)
        a.plot(t, P["q_ref"][:, i], color="tab:blue", lw=1.0, label="q_d (desired)")
        a.plot(t, P["q_cmd"][:, i], color="tab:orange", lw=1.0, ls="--", label="q̃_d (modified, eq. 38)")
        a.plot(t, P["q"][:, i], color="k", lw=0.8, label="q, protected")
        a.plot(t, U["q"][:, i], color="0.6", lw=0.8, ls=":", label="q, unprotected")
        a.set_ylabel(f"{joint_names[i]}\n[{units[i]['q']}]", fontsize=8)
        if limits is not None:
            _limits(a, limits[0][i], limits[1][i], np.concatenate([P["q"][:, i], P["q_ref"][:, i]]), units[i]["q"])
    # The key above the first axes, where it covers no curve.
    ax[0, 0].legend(fontsize=8, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=4, frameon=False)
    _event_key(ax[0, 0], win)
    return fig


def plot_all(protected, unprotected, metrics: dict, out_dir: Path, joint_names, units=None, limits=None) -> list[Path]:
    """Write the five figures into ``out_dir``; returns their paths.

    ``units``: per joint ``{q, v, tau}`` unit names (:attr:`nsmo.Robot.units`); default rad, rad/s, N m.
    ``limits``: (q_min, q_max) per joint, drawn in Figs. 3 and 7 (dashed) where near the curves.
    """
    P, U = protected.signals, unprotected.signals
    units = units or [{"q": "rad", "v": "rad/s", "tau": "N m"}] * len(joint_names)
    win = _windows(metrics["runs"]["protected"])
    tau_s = np.asarray(metrics["tau_s"])
    out_dir = Path(out_dir)
    return [
        _save(fig3_state(P, win, joint_names, units, limits), out_dir / FIGURES[0],
              "Fig. 3 — state x and its estimate x̂ (protected run)"),
        _save(fig4_disturbance(P, U, win, joint_names, units), out_dir / FIGURES[1],
              "Fig. 4 — disturbance τ_d and its reconstruction τ̂_d"),
        _save(fig5_flags(P, U, win, joint_names, units, tau_s), out_dir / FIGURES[2],
              f"Fig. 5 — τ̂_d against τ_s = {tau_s.round(3).tolist()} (N m; N for prismatic joints), "
              "and the strong-disturbance flags"),
        _save(fig6_control(P, U, win, joint_names, units), out_dir / FIGURES[3],
              "Fig. 6 — control input u and its bounds"),
        _save(fig7_trajectory(P, U, win, joint_names, units, limits), out_dir / FIGURES[4],
              "Fig. 7 — desired trajectory and the modified desired trajectory"),
    ]
