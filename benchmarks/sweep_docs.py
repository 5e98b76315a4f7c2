"""docs/sweeps.md's tables from the results: the bundled sweep's answer and what the engines cost.

    nsmo sweep ur5-detection --out benchmarks/results/ur5-detection          # the 1,800 runs (about 11 min here)
    nsmo sweep ur5-detection-nominal --out benchmarks/results/ur5-detection-nominal     # plant = model, 600 runs
    python benchmarks/sweep_engines.py --json benchmarks/results/sweep_engines.json
    python benchmarks/sweep_engines.py --engine ray --json benchmarks/results/sweep_engines_ray.json   # with Ray
    python benchmarks/sweep_docs.py --write-docs

`tests/sweep/test_bundled.py` keeps the docs equal to these results, and the committed rows equal to fresh runs.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
FOLDERS = {"ur5-detection": RESULTS / "ur5-detection", "ur5-detection-nominal": RESULTS / "ur5-detection-nominal"}
DOC = ROOT / "docs" / "sweeps.md"


def answer(folder: Path) -> str:
    """A bundled sweep's report, without its heading."""
    from nsmo.report.sweep import read_rows, report_text, sweep_summary

    meta = json.loads((folder / "sweep.json").read_text())
    rows = read_rows(folder)
    text = report_text(rows, meta).split("\n", 2)[2].strip()
    s = sweep_summary(rows, meta)
    th = meta["thresholds"]
    lines = [text, "", "Thresholds (N m per joint, " + ", ".join(th["joints"]) + "): " + "; ".join(
        f"{o} [" + ", ".join(f"{x:.3g}" for x in th[o]) + "]" for o in s["latency_s"]) + ".",
        f"Median cost of a run here: {s['run_s_median']:.2f} s (3 s simulated, the three observers included)."]
    return "\n".join(lines)


def engines() -> str:
    """What the engines cost (benchmarks/sweep_engines.py's results) and the cost model."""
    doc = json.loads((RESULTS / "sweep_engines.json").read_text())
    ray_path = RESULTS / "sweep_engines_ray.json"
    ray = json.loads(ray_path.read_text())["engine"] if ray_path.is_file() else None
    m, sw, dask = doc["machine"], doc["sweep"], doc["engine"]
    cpu = m.get("cpu") or m.get("processor") or "?"
    lines = [f"Measured on {cpu}, {m.get('cores', m.get('cpu_count', '?'))} cores (`python benchmarks/sweep_engines.py`; "
             "other machines are 2–3 times faster or slower, the ratios hold), a sweep of the paper arm pushed on "
             "either link:", "",
             "| executor | runs | start-up (s) | wall (s) | runs/s after the start-up | executor overhead per run |",
             "|---|---|---|---|---|---|"]
    for label, r in sw.items():
        if isinstance(r, dict):
            lines.append(f"| {label} | {r['runs']} | {r['startup_s']:.1f} | {r['wall_s']:.1f} | {r['runs_per_s']:.2f} | "
                         f"{100 * r['overhead_per_run']:.1f} % of a run ({r['mean_run_s']:.2f} s) |")
    lines += ["", f"Throughput from 1 to 2 local workers: ×{sw['scaling_1_to_2']:.2f}. The start-up is paid once per "
              "sweep: the workers are spawned, import nsmo and evaluate one run to load the robot and the compiled "
              "kernels; each runs its BLAS and OpenMP on one thread (the sweep's parallelism is its runs: with "
              "BLAS threads of their own, the workers' small matrix products contend for the same cores).",
              "", "| engine | start-up of 2 workers (s) | empty task round trip (ms) | 8 × 1 s on 2 workers (s) | "
              "installed (MB) |", "|---|---|---|---|---|"]
    for e in [dask] + ([ray] if ray else []):
        lines.append(f"| {e['engine']} | {e['startup_s']:.2f} | {e['task_roundtrip_ms']:.2f} | "
                     f"{e['eight_1s_tasks_s']:.2f} | {e['installed_MB']:.0f} |")
    run_s = json.loads((FOLDERS["ur5-detection"] / "summary.json").read_text())["run_s_median"]
    choice = (f"**Dask, not Ray.** For runs of 0.1–5 s both engines' per-task costs are far below 5 % of a run "
              f"(Dask's round trip {dask['task_roundtrip_ms']:.1f} ms")
    if ray:
        choice += (f", Ray's {ray['task_roundtrip_ms']:.1f} ms). What decides is the rest: Dask installs in "
                   f"{dask['installed_MB']:.0f} MB of pure Python on top of NumPy and starts 2 workers in "
                   f"{dask['startup_s']:.1f} s; Ray takes {ray['installed_MB']:.0f} MB and {ray['startup_s']:.1f} s")
    else:
        choice += ")"
    lines += ["", choice + ". The process pool needs nothing at all and is the default; Dask is for more than one "
              "machine (`dask scheduler` on one, `dask worker tcp://SCHEDULER:8786` on each of the others, nsmo "
              "installed on all; the rows are written where `nsmo sweep` runs).",
              "", f"**Cost model**: wall ≈ runs × seconds per run / workers, plus a start-up of about a second (and "
              f"the calibration, and for `model = \"identified\"` the identification, about 10 s each, once). A "
              f"`ur5-detection` run takes {run_s:.2f} s here, so its 1,800 runs take about "
              f"{1800 * run_s / 2 / 60:.0f} min on these 2 cores, and 10,000 such runs about "
              f"{10000 * run_s / 64 / 60:.1f} min on 64 cores of a machine like this one."]
    return "\n".join(lines)


def winners() -> str:
    """Which observer wins each row of the comparison, on each plant (the docs say so, whichever it is)."""
    from nsmo.report.sweep import observer_winners, read_rows

    lines = []
    for name, folder in FOLDERS.items():
        for what, best in observer_winners(read_rows(folder)).items():
            lines.append(f"- `{name}`, {what}: **{best}**")
    return "\n".join(lines)


def sections() -> dict:
    return {**{name: answer(folder) for name, folder in FOLDERS.items()}, "winners": winners(), "engines": engines()}


def write_docs() -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from _results import write_sections

    write_sections(DOC, {f"sweep:{key}": body for key, body in sections().items()})


if __name__ == "__main__":
    if "--write-docs" in sys.argv:
        write_docs()
    else:
        for key, body in sections().items():
            print(f"## {key}\n{body}\n")
