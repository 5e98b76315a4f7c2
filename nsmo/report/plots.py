"""The paper's Figs. 3–7 from a protected and an unprotected run (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._figure import LABEL, LEGEND, NOTE, save, subplots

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
        ax.add_artist(Legend(ax, patches, [f"{k} event" for k in kinds], fontsize=LEGEND, loc="upper left", framealpha=0.8))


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
        name = "upper" if x == hi else "lower"              # each dashed line says what it is, inside the axes
        ax.annotate(f"{name} joint limit {x:.3g} {unit}", (0.5, x), xycoords=("axes fraction", "data"),
                    xytext=(0, -2 if x == hi else 2), textcoords="offset points", ha="center",
                    va="top" if x == hi else "bottom", fontsize=NOTE, color="0.35")
    if len(near) < len(finite):
        ax.text(0.995, 0.04, f"limits [{lo:.3g}, {hi:.3g}] {unit}", transform=ax.transAxes, ha="right",
                fontsize=NOTE, color="0.35")


def _windows(metrics_run):
    return [(e["start"], e["end"] + 0.02, e["kind"]) for e in metrics_run["events"] if e["start"] is not None]


def fig3_state(P, win, joint_names, units, limits=None):
    """Fig. 3: the state x = (q, q̇) and its estimate x̂, per joint (protected run ``P``, its signals)."""
    n = P["q"].shape[1]
    fig, ax = subplots(n, 2)
    for i in range(n):
        for c, (key, unit) in enumerate((("q", units[i]["q"]), ("v", units[i]["v"]))):
            a = ax[i, c]
            _shade(a, win)
            a.plot(P["t"], P[key][:, i], color="k", lw=1.0, label=f"{key} (true)")
            a.plot(P["t"], P[key + "_hat"][:, i], color="tab:red", lw=0.8, ls="--", label=f"{key} estimate")
            a.set_ylabel(f"{joint_names[i]}\n{key} [{unit}]", fontsize=LABEL)
            if key == "q" and limits is not None:
                _limits(a, limits[0][i], limits[1][i], P["q"][:, i], unit)
    ax[0, 0].legend(fontsize=LEGEND, loc="upper right")
    ax[0, 1].legend(fontsize=LEGEND, loc="upper right")
    _event_key(ax[0, 0], win)
    return fig


def fig4_disturbance(P, U, win, joint_names, units):
    """Fig. 4: the disturbance τ_d (both runs) and its reconstruction τ̂_d (protected run)."""
    n = P["q"].shape[1]
    fig, ax = subplots(n)
    for i in range(n):
        a = ax[i, 0]
        _shade(a, win)
        a.plot(U["t"], U["tau_d"][:, i], color="0.6", lw=0.8, label="τ_d, unprotected run")
        a.plot(P["t"], P["tau_d"][:, i], color="k", lw=1.0, label="τ_d (true), protected run")
        a.plot(P["t"], P["tau_d_hat"][:, i], color="tab:red", lw=0.8, label="τ̂_d (estimate)")
        a.set_ylabel(f"{joint_names[i]}\n[{units[i]['tau']}]", fontsize=LABEL)
    ax[0, 0].legend(fontsize=LEGEND, loc="upper right", ncol=3)
    _event_key(ax[0, 0], win)
    return fig


def fig5_flags(P, U, win, joint_names, units, tau_s):
    """Fig. 5: τ̂_d against ±τ_s, and the strong-disturbance flags of both runs."""
    n, t = P["q"].shape[1], P["t"]
    fig, ax = subplots(2 * n, height=1.4)
    for i in range(n):
        a = ax[2 * i, 0]
        _shade(a, win)
        a.plot(t, P["tau_d_hat"][:, i], color="tab:red", lw=0.8, label="τ̂_d")
        for s in (-1, 1):
            a.axhline(s * tau_s[i], color="tab:purple", lw=0.8, ls=":")
        a.set_ylabel(f"{joint_names[i]}\nτ̂_d [{units[i]['tau']}]", fontsize=LABEL)
        b = ax[2 * i + 1, 0]
        _shade(b, win)
        b.step(t, P["flags"][:, i].astype(float), where="post", color="tab:red", lw=1.0, label="flag, protected")
        b.step(t, U["flags"][:, i].astype(float) * 0.9, where="post", color="0.5", lw=0.8, label="flag, unprotected (×0.9)")
        b.set_ylim(-0.1, 1.15)
        b.set_ylabel("flag", fontsize=LABEL)
    ax[1, 0].legend(fontsize=LEGEND, loc="upper right", ncol=2)
    _event_key(ax[0, 0], win)
    return fig


def fig6_control(P, U, win, joint_names, units):
    """Fig. 6: the control input u of both runs and the bounds ±u_δ of eq. (36)."""
    n, t = P["q"].shape[1], P["t"]
    fig, ax = subplots(n)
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
        a.set_ylabel(f"{joint_names[i]}\n[{units[i]['tau']}]", fontsize=LABEL)
    ax[0, 0].legend(fontsize=LEGEND, loc="upper right", ncol=3)
    _event_key(ax[0, 0], win)
    return fig


def fig7_trajectory(P, U, win, joint_names, units, limits=None):
    """Fig. 7: the desired trajectory q_d, the modified one q̃_d (eq. 38) and the motion of both runs."""
    n, t = P["q"].shape[1], P["t"]
    fig, ax = subplots(n)
    for i in range(n):
        a = ax[i, 0]
        _shade(a, win)
        a.plot(t, P["q_ref"][:, i], color="tab:blue", lw=1.0, label="q_d (desired)")
        a.plot(t, P["q_cmd"][:, i], color="tab:orange", lw=1.0, ls="--", label="q̃_d (modified, eq. 38)")
        a.plot(t, P["q"][:, i], color="k", lw=0.8, label="q, protected")
        a.plot(t, U["q"][:, i], color="0.6", lw=0.8, ls=":", label="q, unprotected")
        a.set_ylabel(f"{joint_names[i]}\n[{units[i]['q']}]", fontsize=LABEL)
        if limits is not None:
            _limits(a, limits[0][i], limits[1][i], np.concatenate([P["q"][:, i], P["q_ref"][:, i]]), units[i]["q"])
    # The key above the first axes, where it covers no curve.
    ax[0, 0].legend(fontsize=LEGEND, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=4, frameon=False)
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
        save(fig3_state(P, win, joint_names, units, limits), out_dir / FIGURES[0],
              "Fig. 3 — state x and its estimate x̂ (protected run)"),
        save(fig4_disturbance(P, U, win, joint_names, units), out_dir / FIGURES[1],
              "Fig. 4 — disturbance τ_d and its reconstruction τ̂_d"),
        save(fig5_flags(P, U, win, joint_names, units, tau_s), out_dir / FIGURES[2],
              f"Fig. 5 — τ̂_d against τ_s = {tau_s.round(3).tolist()} (N m; N for prismatic joints), "
              "and the strong-disturbance flags"),
        save(fig6_control(P, U, win, joint_names, units), out_dir / FIGURES[3],
              "Fig. 6 — control input u and its bounds"),
        save(fig7_trajectory(P, U, win, joint_names, units, limits), out_dir / FIGURES[4],
              "Fig. 7 — desired trajectory and the modified desired trajectory"),
    ]
