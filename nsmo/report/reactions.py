"""The reaction benchmark's rows and table (``benchmarks/reactions.py``, docs/reactions.md): every reaction on the
cases of :mod:`nsmo.sim.reactions`, side by side with no reaction and the paper's Strategies 1 and 2."""

from __future__ import annotations

import numpy as np

from ..errors import NsmoError
from .metrics import FORCE_LIMIT_N, contact_points, run_metrics

__all__ = ["REACTION_ORDER", "reaction_row", "reaction_table"]

#: The columns of the comparison: no reaction (flags only), the paper's strategies, then the new reactions.
REACTION_ORDER = (0, 1, 2, "stop0", "stop1", "stop2", "retract", "float", "admittance")
_ROBOTS = {"paper_2dof": "paper arm", "ur5": "UR5", "panda": "Panda"}


def reaction_row(robot: str, event: str, speed: float, strategy, torque_rate_limit=None, **protection) -> dict:
    """One case run once (deterministic): robot, event, speed, reaction, peak contact force (N), time to rest after
    the flag (s, ``None`` if the arm is not at rest within the run), stopping distance of the contact point (m),
    the flag's latency, the time above :data:`~nsmo.report.metrics.FORCE_LIMIT_N`, the energy into the contact,
    and the largest torque commanded relative to the effort limits (``torque_rate_limit``: the drives', N m/s, as
    :func:`nsmo.sim.reactions.reaction_case` takes it, as it takes other ``[protection]`` keys in ``protection``)."""
    from ..sim import run_scenario
    from ..sim.reactions import reaction_case

    sc = reaction_case(robot, event, speed, strategy, torque_rate_limit=torque_rate_limit, **protection)
    try:
        log = run_scenario(sc, protected=strategy != 0)
    except NsmoError as exc:                  # the arm thrown out of the plausible: a result, not a crash
        return {"robot": robot, "event": event, "speed_m_s": speed, "reaction": str(strategy), "peak_force_N": None,
                "error": str(exc).split(": ", 1)[-1]}
    ev = run_metrics(log, sc.protection.tau_s, sc.dt, contact_points(sc))["events"][0]
    r = ev["reaction"] or {}
    flag, rest = r.get("flag_s"), r.get("rest_s")
    lim = sc.robot.tau_max
    u = np.abs(log.signals["u"])
    return {"robot": robot, "event": event, "speed_m_s": speed, "reaction": str(strategy),
            "peak_force_N": round(ev["peak_force_N"], 2),
            "flag_s": flag, "rest_after_flag_s": None if rest is None or flag is None else round(rest - flag, 4),
            "stop_distance_m": None if r.get("stop_distance_m") is None else round(r["stop_distance_m"], 4),
            "above_limit_s": r.get("above_limit_s"), "energy_J": None if r.get("energy_J") is None
            else round(r["energy_J"], 4),
            "peak_torque_ratio": round(float((u / np.where(np.isfinite(lim), lim, np.inf)).max()), 4)}


def reaction_table(rows: list) -> str:
    """The Markdown table of docs/reactions.md: per case, each reaction's peak force (N), time to rest after the
    flag (ms) and stopping distance (mm)."""
    cases = []
    for r in rows:
        key = (r["robot"], r["event"], r["speed_m_s"])
        if key not in cases:
            cases.append(key)
    cell = {(r["robot"], r["event"], r["speed_m_s"], r["reaction"]): r for r in rows}
    names = [str(s) for s in REACTION_ORDER]
    head = ["none" if s == "0" else f"Strategy {s}" if s in ("1", "2") else s for s in names]
    lines = [f"Peak contact force (N) / time to rest after the flag (ms) / stopping distance of the contact point (mm); "
             f"**bold**: above {FORCE_LIMIT_N:g} N; -: not at rest within the run; diverged: the "
             "plant left the plausible (the run stops there).", "",
             "| robot | event | speed m/s | " + " | ".join(head) + " |", "| --- | --- | --- |" + " --- |" * len(names)]
    for robot, event, speed in cases:
        out = []
        for s in names:
            r = cell.get((robot, event, speed, s))
            if r is None or r["peak_force_N"] is None:
                out.append("" if r is None else "diverged")
                continue
            f = f"{r['peak_force_N']:.0f}"
            f = f"**{f}**" if r["peak_force_N"] > FORCE_LIMIT_N else f
            rest = "-" if r["rest_after_flag_s"] is None else f"{1e3 * r['rest_after_flag_s']:.0f}"
            dist = "-" if r["stop_distance_m"] is None else f"{1e3 * r['stop_distance_m']:.0f}"
            out.append(f"{f} / {rest} / {dist}")
        lines.append(f"| {_ROBOTS.get(robot, robot)} | {event} | {speed:g} | " + " | ".join(out) + " |")
    return "\n".join(lines)
