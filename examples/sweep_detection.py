"""A small Monte Carlo sweep: how hard must a push on the paper arm be to be detected, by each observer?

    python examples/sweep_detection.py            # 48 runs on every core, a few seconds

The sweep file is written here (copy it and change the scenario, the event, the grid, the draws); the rows are
Parquet files in sweep-example/rows, and the report is sweep-example/report.md (docs/sweeps.md).
"""

from pathlib import Path

from nsmo.report.sweep import detection_curves, read_rows, smallest_detected, write_sweep_report
from nsmo.sweep import load_sweep, run_sweep

SWEEP = """
name = "push-sweep"
scenario = "paper-2dof"
duration = 2.5
draws = 8
seed = 3
[calibration]
duration = 2.5
[event]
kind = "push"
start = 1.5
duration = 0.1
[grid]
"event.frame" = ["@link:0", "@link:1"]
"event.force" = [2.0, 10.0, 50.0]
[random]
"event.start" = { uniform = [1.2, 2.0] }
"event.direction" = { direction = true }
"""
Path("push-sweep.toml").write_text(SWEEP)



def main() -> None:
    run = run_sweep(load_sweep("push-sweep.toml"), "sweep-example", quiet=True)
    print(f"{run.done} runs on {run.workers} {run.engine} workers in {run.wall_s:.1f} s, {run.failed} failed")
    rows = read_rows("sweep-example")
    for observer, links in smallest_detected(detection_curves(rows)).items():
        for link, point in links.items():
            found = "none of the forces" if point is None else f"{point['magnitude']:g} N ({point['detected']}/{point['runs']})"
            print(f"{observer:8s} {link:8s} detected within 50 ms from {found}")
    write_sweep_report("sweep-example")
    print("report: sweep-example/report.md")


if __name__ == "__main__":        # the workers are fresh interpreters that import this file: only here does it run
    main()
