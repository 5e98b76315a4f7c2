"""Sweep engines measured on this machine: the process pool's scaling and overhead, Dask's and Ray's costs.

    python benchmarks/sweep_engines.py [--json benchmarks/results/sweep_engines.json] [--runs 40]
    python benchmarks/sweep_engines.py --engine ray --json benchmarks/results/sweep_engines_ray.json
        # in an environment with Ray (pip install ray); nsmo need not be installed there

Default (in nsmo's environment): a sweep of `--runs` runs of the bundled paper arm pushed on either link
(SWEEP below) through `nsmo.sweep.run_sweep` with 1 and 2 local workers, and on a Dask `LocalCluster` of 2
single-threaded worker processes; per engine the wall time of the runs (the calibration before them excluded),
its start-up (starting and warming the workers, once per sweep), the runs per second after it, the sum of the runs'
own times, and the executor's overhead per run after the start-up: (workers x (wall - start-up) - sum of the runs'
times) / runs, as a share of the mean run. Then the engines' own costs: start-up of a 2-worker cluster, per-task round trip of an empty task (200 of
them), and 8 tasks of 1 s of arithmetic on 2 workers against the ideal 4 s; and the size of the packages installed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

SWEEP = """
name = "engine-bench"
scenario = "paper-2dof"
duration = 3.0
draws = {draws}
seed = 7
[calibration]
duration = 3.0
[event]
kind = "push"
start = 1.5
duration = 0.1
direction = [0.0, 1.0, 0.0]
[grid]
"event.frame" = ["@link:0", "@link:1"]
"event.force" = [2.0, 8.0]
[random]
"event.start" = {{ uniform = [1.2, 2.5] }}
"event.direction" = {{ direction = true }}
"""


def busy(seconds: float) -> float:
    """Arithmetic for about ``seconds`` of one core (a stand-in for a sweep run)."""
    t0, x = time.perf_counter(), 0.0
    while time.perf_counter() - t0 < seconds:
        for i in range(1000):
            x += i * 1e-9
    return x


def noop(i: int) -> int:
    return i


def _size_mb(*packages: str) -> float:
    import importlib.util

    total = 0
    for name in packages:
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.submodule_search_locations:
            continue
        for root in spec.submodule_search_locations:
            for dirpath, _, files in os.walk(root):
                total += sum(os.path.getsize(os.path.join(dirpath, f)) for f in files)
    return total / 2**20


def engine_costs(engine: str) -> dict:
    """Start-up, per-task round trip, 8 x 1 s on 2 workers, installed size (MB) of the engine's own packages."""
    t0 = time.perf_counter()
    if engine == "dask":
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
        client.submit(noop, 0).result()
        start = time.perf_counter() - t0

        def run(fn, args):
            return client.gather([client.submit(fn, a, pure=False) for a in args])
        size = _size_mb("dask", "distributed", "tornado", "msgpack", "cloudpickle", "toolz", "tblib", "zict",
                        "sortedcontainers", "psutil")
    else:
        import ray

        ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
        rnoop, rbusy = ray.remote(noop), ray.remote(busy)
        ray.get(rnoop.remote(0))
        start = time.perf_counter() - t0

        def run(fn, args):
            remote = rnoop if fn is noop else rbusy
            return ray.get([remote.remote(a) for a in args])
        size = _size_mb("ray", "grpc", "google", "msgpack", "jsonschema", "requests")
    t0 = time.perf_counter()
    run(noop, list(range(200)))
    per_task = (time.perf_counter() - t0) / 200
    t0 = time.perf_counter()
    run(busy, [1.0] * 8)
    eight = time.perf_counter() - t0
    if engine == "dask":
        client.close()
        cluster.close()
    else:
        ray.shutdown()
    return {"engine": engine, "startup_s": start, "task_roundtrip_ms": per_task * 1e3, "eight_1s_tasks_s": eight,
            "overhead_vs_ideal": eight / 4.0 - 1.0, "installed_MB": size}


def sweep_scaling(runs: int) -> dict:
    from nsmo.report.sweep import read_rows
    from nsmo.sweep import load_sweep, run_sweep

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "engine-bench.toml"
        path.write_text(SWEEP.format(draws=max(1, runs // 4)))
        sweep = load_sweep(path)
        cluster = None
        for label, workers, use_dask in (("pool, 1 worker", 1, False), ("pool, 2 workers", 2, False),
                                         ("dask LocalCluster, 2 workers", 2, True)):
            address = None
            if use_dask:
                from distributed import LocalCluster

                cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
                address = cluster.scheduler_address
            folder = Path(tmp) / label.replace(" ", "_").replace(",", "")
            res = run_sweep(sweep, folder, workers=workers, cluster=address, quiet=True)
            rows = read_rows(folder)
            own = float(rows["wall_s"].sum())
            busy_s = res.wall_s - res.startup_s
            out[label] = {"runs": res.ran, "wall_s": res.wall_s, "startup_s": res.startup_s, "runs_per_s": res.ran / busy_s,
                          "sum_run_s": own, "mean_run_s": own / res.ran,
                          "overhead_per_run": (res.workers * busy_s - own) / res.ran / (own / res.ran)}
            if cluster is not None:
                cluster.close()
                cluster = None
    one, two = out["pool, 1 worker"], out["pool, 2 workers"]
    out["scaling_1_to_2"] = two["runs_per_s"] / one["runs_per_s"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--engine", choices=("dask", "ray"), help="only this engine's own costs (--engine ray in an "
                                                               "environment with Ray)")
    args = ap.parse_args(argv)
    from platform import processor, python_version

    doc = {"machine": {"cpu": processor() or os.uname().machine, "cores": os.cpu_count(), "python": python_version()}}
    if args.engine:
        doc["engine"] = engine_costs(args.engine)
    else:
        from nsmo.report.bench import machine

        doc["machine"] = machine()
        doc["sweep"] = sweep_scaling(args.runs)
        doc["engine"] = engine_costs("dask")
    print(json.dumps(doc, indent=2))
    if args.json:
        from _results import write_json

        write_json(args.json, doc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
