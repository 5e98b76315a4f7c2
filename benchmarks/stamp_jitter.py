"""Stamp jitter: where a log's sensitivity to it comes from, and what `stamps="auto"` removes (docs/logs.md).

    python benchmarks/stamp_jitter.py [--json benchmarks/results/stamp_jitter.json]   # about 30 s
    python benchmarks/stamp_jitter.py --write-docs     # docs/logs.md's table from a fresh run

The paper arm's `paper-2dof` motion (12 s, the rope at 1.5 s and the ball at 5 s and 10 s, unprotected: flags
only) is logged at 500 Hz with 2^20-count encoders, in two ways:

* **periodic samples, jittered stamps** (a driver stamping each message when the PC receives it): the positions
  are taken at k T, the stamps are k T + e_k;
* **jittered samples, true stamps** (an arm sampling irregularly, each sample stamped when taken): the positions
  are taken at k T + e_k, and so stamped;

with e_k uniform in ±J (seeded). Each log is estimated with `stamps="measured"` (the stamps as they are) and with
`stamps="auto"` (the default: samples on the grid fitted to the stamps when all are within 0.3 periods of it),
against thresholds calibrated as 3 × the largest |τ̂_d| on the contact-free parts of the jitter-free log. The
figure is the flagged time; the events alone flag the first row's.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "logs.md"
RATE, COUNTS, DURATION = 500.0, 2.0**20, 12.0
JITTERS_US = (0.0, 5.0, 20.0, 50.0)
QUIET = ((1.0, 1.4), (3.0, 4.9), (6.0, 9.9))          # contact-free parts of the motion, s


def _motion():
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof").replace(duration=DURATION)
    S = run_scenario(sc, protected=False).signals
    return sc, CubicSpline(S["t"], S["q"]), CubicSpline(S["t"], S["u"])


def run() -> dict:
    import nsmo
    from nsmo.detect import estimate_log
    from nsmo.io import JointLog
    from nsmo.sim import quantize

    robot = nsmo.load_robot("paper_2dof")
    sc, q_of, u_of = _motion()
    grid = np.arange(int((DURATION - 0.1) * RATE)) / RATE
    res = 2 * np.pi / COUNTS

    def estimate(times, stamps, mode, tau_s=None):
        log = JointLog(stamps, quantize(q_of(times), COUNTS), robot.joint_names, tau=u_of(times))
        pp = sc.protection.replace(strategy=0, **({} if tau_s is None else {"tau_s": tau_s}))
        return estimate_log(robot, log.resample(RATE, stamps=mode), protection=pp, encoder_resolution=res)

    clean = estimate(grid, grid, "measured")
    quiet = np.any([(clean.t > a) & (clean.t < b) for a, b in QUIET], axis=0)
    tau_s = np.round(3 * np.abs(clean.tau_d_hat[quiet]).max(axis=0), 4)
    rows = []
    for j_us in JITTERS_US:
        e = np.random.default_rng(0).uniform(-j_us, j_us, grid.size) * 1e-6
        row = {"jitter_us": j_us}
        for case, (times, stamps) in {"stamps": (grid, grid + e), "samples": (grid + e, grid + e)}.items():
            for mode in ("measured", "auto"):
                est = estimate(times, stamps, mode, tau_s)
                row[f"{case}_{mode}_flagged_s"] = round(float(est.flags.any(axis=1).sum() * est.dt), 3)
        rows.append(row)
    return {"rate_hz": RATE, "encoder_counts": COUNTS, "bandwidth_rad_s": clean.gains.bandwidth,
            "tau_s": tau_s.tolist(), "rows": rows}


def table(out: dict) -> str:
    lines = ["| stamp jitter | periodic samples, jittered stamps: measured | auto | jittered samples, true stamps: "
             "measured | auto |", "| --- | --- | --- | --- | --- |"]
    for r in out["rows"]:
        lines.append(f"| ±{r['jitter_us']:g} µs | {r['stamps_measured_flagged_s']:.2f} s | "
                     f"{r['stamps_auto_flagged_s']:.2f} s "
                     f"| {r['samples_measured_flagged_s']:.2f} s | {r['samples_auto_flagged_s']:.2f} s |")
    return "\n".join(lines)


def write_docs(out: dict) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from _results import write_sections

    write_sections(DOC, {"stamp_jitter": table(out)})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks" / "results" / "stamp_jitter.json")
    ap.add_argument("--write-docs", action="store_true", help="also rewrite docs/logs.md's table")
    args = ap.parse_args(argv)
    out = run()
    print(table(out))
    args.json.write_text(json.dumps(out, indent=2) + "\n")
    if args.write_docs:
        write_docs(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
