"""Why stop category 2 held with the controller's own gains misses 50 ms on the UR5 at 0.5 m/s, and the hold
stiffness that meets it (docs/reactions.md, "Stops on the UR5"; issue 22).

    python benchmarks/stop2_hold.py                # the analysis below, printed (a few seconds)
    python benchmarks/stop2_hold.py --write-docs   # and the hold sweep (32 runs, about 10 s), into docs/reactions.md

The analysis: for the UR5's two 0.5 m/s cases of the reaction benchmark (nsmo.sim.reactions), stop2 held with the controller's
poles (−40, −80; ``hold_poles`` none), and the same scenario with the plant equal to the model (same thresholds):
the time from the flag to rest, when the stop's
reference comes to rest and the fastest joint then, and how long the contact lasts after the flag. For the ball,
over the hold while the ball still presses (from 10 ms after the stop's end): the median rate at which the ball's
torque on the elbow changes, the elbow's position-loop stiffness M_33 k_p at the flag (k_p the controller's position
gain, the product of its poles), their ratio (a held pose gives way at about the load's rate over its stiffness)
and the elbow's median speed. The sweep (:func:`sweep`): stop2 on the benchmark's four cases per hold.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from nsmo.report.metrics import run_metrics
from nsmo.report.reactions import reaction_row
from nsmo.sim import run_scenario
from nsmo.sim.reactions import HOLD_POLES, reaction_case

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from _results import write_sections  # noqa: E402

ELBOW = 2


def case(event: str, same_plant: bool) -> dict:
    """The analysis's figures of one UR5 case at 0.5 m/s (module docstring), stop2 held with the controller's poles;
    time to rest as the reaction benchmark's metrics count it (nsmo.report.metrics)."""
    sc = reaction_case("ur5", event, 0.5, "stop2", hold_poles=None)
    if same_plant:
        sc = sc.replace(plant_robot=None, plant=None)
    log = run_scenario(sc, protected=True)
    S, dt = log.signals, sc.dt
    r = run_metrics(log, sc.protection.tau_s, dt)["events"][0]["reaction"]
    flag = int(np.argmax(S["flags"].any(axis=1)))
    held = flag + int(np.argmax(np.abs(S["v_cmd"][flag:]).max(axis=1) == 0.0))     # the stop's reference at rest
    touching = np.flatnonzero(S["force"][flag:, 0] > 0)
    end = flag + (touching[-1] + 1 if len(touching) else 0)
    out = {"rest_ms": (r["rest_s"] - r["flag_s"]) * 1e3, "contact_after_flag_ms": (end - flag) * dt * 1e3,
           "held_ms": (held - flag) * dt * 1e3, "speed_at_hold": float(np.abs(S["v"][held]).max()),
           "joint_at_hold": int(np.abs(S["v"][held]).argmax())}
    if event == "ball":                       # the hold while the ball still presses, from 10 ms after the stop's end
        M = pin.crba(sc.robot.model, sc.robot.model.createData(), S["q_hat"][flag])
        kp = abs(float(sc.controller.K[sc.robot.n + ELBOW, ELBOW]))
        w = slice(held + int(round(0.01 / dt)), end)
        rate = np.abs(np.diff(S["tau_env"][w, ELBOW])) / dt
        out.update(elbow_stiffness=float(M[ELBOW, ELBOW] * kp), elbow_load_rate=float(np.median(rate)),
                   elbow_speed=float(np.median(np.abs(S["v"][w, ELBOW]))))
    return out


#: The hold poles the sweep tries on the UR5 (the controller's own first), and the arms it then tries the UR5's on.
SWEEP = (None, (-60.0, -120.0), (-100.0, -200.0), (-120.0, -240.0), (-160.0, -320.0), (-200.0, -400.0))
CASES = (("clamp", 0.25), ("clamp", 0.5), ("ball", 0.25), ("ball", 0.5))


def sweep(holds=None) -> list[dict]:
    """stop2 on the four cases per (robot, hold poles) of ``holds``, by default the UR5 with each hold of
    :data:`SWEEP`, then the Panda and the paper arm with the UR5's (``nsmo.sim.reactions.HOLD_POLES``): time from the
    flag to rest and peak contact force per case."""
    if holds is None:
        holds = [("ur5", poles) for poles in SWEEP] + [(r, HOLD_POLES["ur5"]) for r in ("panda", "paper_2dof")]
    rows = [{"robot": robot, "hold_poles": poles} for robot, poles in holds]
    for row in rows:
        poles = None if row["hold_poles"] is None else list(row["hold_poles"])
        for event, speed in CASES:       # the reaction benchmark's row of the case, with this hold
            r = reaction_row(row["robot"], event, speed, "stop2", hold_poles=poles)
            rest = r.get("rest_after_flag_s")         # none: not at rest within the run (or it diverged)
            row[f"{event} {speed}"] = (float("inf") if rest is None else 1e3 * rest, r["peak_force_N"])
    return rows


def sweep_table(rows: list[dict]) -> str:
    """The sweep as docs/reactions.md shows it: per robot and hold, ms from the flag to rest / peak N, per case."""
    head = " | ".join(f"{e} {s} m/s" for e, s in CASES)
    lines = ["Measured by `python benchmarks/stop2_hold.py --write-docs`: ms from the flag to rest / peak contact force "
             "in N, stop2 on the reaction benchmark's cases.", "", f"| robot | hold poles, rad/s | {head} |",
             "|---|---|" + "---|" * len(CASES)]
    for row in rows:
        poles = "the controller's (−40, −80)" if row["hold_poles"] is None else \
            ", ".join(f"{p:g}".replace("-", "−") for p in row["hold_poles"])
        cells = []
        for e, s in CASES:
            ms, force = row[f"{e} {s}"]
            cell = "diverged" if force is None else f"{ms:.0f} / {force:.0f}"
            cells.append(f"**{cell}**" if ms > 50 else cell)
        name = {"ur5": "UR5", "panda": "Panda", "paper_2dof": "paper arm"}[row["robot"]]
        lines.append(f"| {name} | {poles} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    for event in ("ball", "clamp"):
        for same in (False, True):
            r = case(event, same)
            line = (f"{event:5s} plant {'= model' if same else '!= model'}: at rest {r['rest_ms']:.0f} ms after the "
                    f"flag; the stop's reference at rest at {r['held_ms']:.0f} ms, joint {r['joint_at_hold'] + 1} "
                    f"then at {r['speed_at_hold']:.3f} rad/s; contact until {r['contact_after_flag_ms']:.0f} ms")
            if event == "ball":
                line += (f"; while it presses on the hold: the ball's torque on the elbow changes at {r['elbow_load_rate']:.0f}"
                         f" N m/s (median), over M33 kp = {r['elbow_stiffness']:.0f} N m/rad that is "
                         f"{r['elbow_load_rate'] / r['elbow_stiffness']:.3f} rad/s; the elbow moves at "
                         f"{r['elbow_speed']:.3f} rad/s (median)")
            print(line)
    if "--write-docs" in sys.argv:
        table = sweep_table(sweep())
        print(table)
        write_sections(ROOT / "docs" / "reactions.md", {"reactions:hold": table})


if __name__ == "__main__":
    main()
