r"""Running a sweep: on a local process pool (the default) or on a Dask cluster, into a folder that resumes.

The folder (``nsmo sweep SWEEP --out DIR``)::

    sweep.toml        the sweep file as given
    sweep.json        name, fingerprint, run count, every observer's calibrated thresholds, versions
    rows/part-*.parquet   one row per run (nsmo.sweep.evaluate), written in batches, each file complete or absent
    summary.json      runs done and failed, wall time, engine and workers, and the report's figures
    report.md, detection.png   the report (nsmo.report.sweep)

A run's row depends on the sweep file and its index alone, so a sweep resumes where it stopped (the runs whose rows
are in ``rows/`` are skipped) and gives the same rows on any executor and any number of workers. A run that fails
records its error and the sweep goes on.

Why Dask and not Ray (measured here, ``python benchmarks/sweep_engines.py``; docs/sweeps.md has the figures):
for tasks of 0.1–5 s both engines' per-task costs are far below 5 % (a round trip of about 2 ms for Dask, under
1 ms for Ray); what decides is the rest: Dask's scheduler is about 30 MB of pure Python on top of NumPy and starts
two workers in half a second, Ray is about 240 MB and takes 3.5 s.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..errors import ConfigError, NsmoError
from ..report.sweep import arrow, read_rows
from .evaluate import build_scenario, calibrate_observers, column_types, evaluate_run
from .prepare import EXCITATION_S, identified_model
from .spec import Sweep

__all__ = ["SweepInterrupted", "SweepRun", "check_sweep", "connect", "run_sweep"]

#: Rows are written to a new part file every FLUSH_ROWS rows or FLUSH_S seconds, whichever comes first; a call that
#: ends with every run done merges the parts into one.
FLUSH_ROWS, FLUSH_S = 500, 30.0
#: A sweep's scenarios are built (and so checked) for the first draw of at most this many grid points before any run.
CHECK_POINTS = 100


class SweepInterrupted(NsmoError):
    """A sweep stopped by the user (Ctrl-C): the rows done are saved; the same command resumes it."""


class SweepRun(NamedTuple):
    """What :func:`run_sweep` did: the folder, runs in the sweep, done (now, in all), failed (in all), wall time of
    its runs (from starting the workers to the last row), of which ``startup_s`` went to starting and warming the
    workers, the engine and its workers."""

    folder: Path
    runs: int
    ran: int
    done: int
    failed: int
    wall_s: float
    engine: str
    workers: int
    startup_s: float = 0.0


def check_sweep(sweep: Sweep) -> None:
    """Build the scenario of the first draw of every grid point (up to :data:`CHECK_POINTS`): a parameter the
    scenario does not have, or a value it refuses, is a named error before any run starts."""
    points = len(sweep.grid_points)
    for index in range(min(points, CHECK_POINTS)):
        build_scenario(sweep, sweep.parameters(index))


def connect(address: str):
    """A Dask client of the cluster at ``address`` (``tcp://host:port``, as its scheduler prints it).

    Raises:
        NsmoError: Dask not installed, or no scheduler answering at the address within 10 s.
    """
    try:
        from distributed import Client
    except ImportError:
        raise NsmoError("--cluster needs Dask's distributed scheduler: pip install 'dask[distributed]'") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise NsmoError(f"--cluster {address}: no Dask scheduler reachable there ({type(exc).__name__}: {exc}); "
                        "start one with `dask scheduler` and workers with `dask worker ADDRESS`") from None


def _open_folder(sweep: Sweep, out: Path) -> dict | None:
    """The folder's record of this sweep (``None`` for a new folder); refuses a folder holding anything else."""
    meta = out / "sweep.json"
    if meta.is_file():
        try:
            held = json.loads(meta.read_text())
        except (OSError, ValueError):
            held = {}
        if held.get("fingerprint") != sweep.fingerprint():
            raise ConfigError(str(out), "--out", str(out),
                              f"an empty folder or one holding this sweep; it holds sweep '{held.get('name')}' "
                              f"(fingerprint {held.get('fingerprint')}, not {sweep.fingerprint()}): give another "
                              "--out, or delete it")
        return held
    unfinished = {"model", "sweep.toml", "sweep.json.tmp"}      # a preparation that stopped: it starts again
    if out.exists() and (not out.is_dir() or any(p.name not in unfinished for p in out.iterdir())):
        raise ConfigError(str(out), "--out", str(out), "an empty folder or one holding this sweep (it holds other "
                                                       "files and no sweep.json)")
    return None


class _Writer:
    """Rows gathered and written as Parquet part files, each written whole to a temporary name and renamed."""

    def __init__(self, folder: Path, sweep: Sweep):
        self.folder = folder / "rows"
        self.folder.mkdir(parents=True, exist_ok=True)
        self.types = column_types(sweep)
        self.rows: list[dict] = []
        self.part = len(list(self.folder.glob("part-*.parquet")))
        self.last = time.monotonic()

    def add(self, row: dict) -> None:
        self.rows.append(row)
        if len(self.rows) >= FLUSH_ROWS or time.monotonic() - self.last >= FLUSH_S:
            self.flush()

    def flush(self) -> None:
        self.last = time.monotonic()
        if self.rows:
            self._write({c: [r[c] for r in sorted(self.rows, key=lambda r: r["index"])] for c in self.types})
            self.rows = []

    def _write(self, columns: dict) -> Path:
        pa, pq = arrow()
        table = pa.table({c: pa.array(columns[c], type=t) for c, t in self.types.items()})
        while (self.folder / f"part-{self.part:05d}.parquet").exists():
            self.part += 1
        final = self.folder / f"part-{self.part:05d}.parquet"
        tmp = final.with_suffix(".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, final)
        self.part += 1
        return final

    def compact(self) -> None:
        """Merge every part into one: the merged file is written whole first, then the others are removed (rows
        read twice in between count once, :func:`~nsmo.report.sweep.read_rows`)."""
        parts = sorted(self.folder.glob("part-*.parquet"))
        if len(parts) < 2:
            return
        rows = read_rows(self.folder.parent)
        merged = self._write({c: rows[c].tolist() for c in self.types})
        for p in parts:
            if p != merged:
                p.unlink()


_WORKER: dict = {}


def _init_worker(sweep: Sweep, thresholds: dict) -> None:
    """A pool worker's start: the sweep kept for its tasks, and one run evaluated and dropped, so that loading the
    robot and the compiled kernels is not paid by the first run it reports."""
    _WORKER["sweep"], _WORKER["thresholds"] = sweep, thresholds
    evaluate_run(sweep, thresholds, 0)


def _pool_task(index: int) -> dict:
    return evaluate_run(_WORKER["sweep"], _WORKER["thresholds"], index)


def _ready() -> bool:
    return True


def _warm_dask_worker(sweep: Sweep, thresholds: dict) -> bool:
    evaluate_run(sweep, thresholds, 0)
    return True


#: A worker's BLAS and OpenMP libraries run one thread each: a sweep's parallelism is its runs, and workers whose
#: small matrix products spread over every core contend for the cores the other workers run on (Dask's workers set
#: the same by default).
ONE_THREAD = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")}


class _one_thread_children:
    """While a pool starts its (spawned) workers, the environment they inherit has :data:`ONE_THREAD`."""

    def __enter__(self):
        self.saved = {k: os.environ.get(k) for k in ONE_THREAD}
        os.environ.update(ONE_THREAD)

    def __exit__(self, *exc):
        for k, v in self.saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _say(quiet: bool, text: str) -> None:
    if not quiet:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()


def _progress(done: int, total: int, t0: float, quiet: bool, last: list) -> None:
    """A progress line with the rate and the ETA, every 2 s at most (and at the end)."""
    now = time.perf_counter()
    if quiet or (now - last[0] < 2.0 and done < total):
        return
    last[0] = now
    rate = done / max(now - t0, 1e-9)
    eta = (total - done) / rate if rate > 0 else float("inf")
    eta_text = f"{eta // 60:.0f} min {eta % 60:02.0f} s" if np.isfinite(eta) else "?"
    _say(False, f"sweep: {done}/{total} runs, {rate:.2f} runs/s, ETA {eta_text}")


def run_sweep(sweep: Sweep, out, *, workers: int | None = None, cluster: str | None = None, limit: int | None = None,
              quiet: bool = False) -> SweepRun:
    """Run a sweep's runs not yet in ``out`` (all of them, or the first ``limit``) and write the folder.

    Args:
        sweep: From :func:`nsmo.sweep.load_sweep`.
        out: The sweep folder (module docstring): new, empty, or holding this sweep (then it resumes).
        workers: Local processes (default: every core); ignored with ``cluster``.
        cluster: A Dask scheduler's address: the runs go there (its workers need nsmo installed).
        limit: Only the runs with index < limit.

    Raises:
        ConfigError: A bad parameter or value, or a folder holding another sweep — before any run starts.
        NsmoError: An unreachable cluster, before any run starts; SweepInterrupted on Ctrl-C (rows saved).
    """
    if limit is not None and limit < 1:
        raise ConfigError(sweep.source, "--limit", limit, "a positive number of runs")
    if workers is not None and workers < 1:
        raise ConfigError(sweep.source, "--workers", workers, "a positive number of processes")
    out = Path(out)
    client = connect(cluster) if cluster else None
    try:
        return _run(sweep, out, client, workers or os.cpu_count() or 1, limit, quiet)
    finally:
        if client is not None:
            client.close()


def _prepare(sweep: Sweep, out: Path, quiet: bool) -> tuple[Sweep, dict]:
    """A new folder: the identified model (``model = "identified"``), every observer's thresholds, ``sweep.toml``
    and, written last and whole, ``sweep.json``; the sweep with its model's path."""
    from ..report.folder import versions

    fingerprint = sweep.fingerprint()
    out.mkdir(parents=True, exist_ok=True)
    if sweep.model == "identified":
        _say(quiet, f"sweep: identifying the plant from a {EXCITATION_S:g} s excitation, as the bring-up does ...")
        base, _ = build_scenario(dataclasses.replace(sweep, model=None), {}, calibration=True)
        sweep = identified_model(sweep, out / "model", base)
    _say(quiet, f"sweep: calibrating {', '.join(sweep.observers)} on {sweep.calibration['duration']:g} s of "
                "contact-free motion ...")
    thresholds = calibrate_observers(sweep)
    (out / "sweep.toml").write_text(Path(sweep.source).read_text())
    model = sweep.model
    if model is not None and Path(model).resolve().is_relative_to(out.resolve()):
        model = str(Path(model).resolve().relative_to(out.resolve()))     # the folder can move
    meta = {"name": sweep.name, "fingerprint": fingerprint, "source": sweep.source, "runs": sweep.runs,
            "model": model, "thresholds": thresholds, "versions": versions()}
    tmp = out / "sweep.json.tmp"
    tmp.write_text(json.dumps(meta, indent=2))
    os.replace(tmp, out / "sweep.json")
    return sweep, thresholds


def _run(sweep: Sweep, out: Path, client, workers: int, limit: int | None, quiet: bool) -> SweepRun:
    held = _open_folder(sweep, out)
    if held is None:                   # checked before the identification's minute and the calibration
        check_sweep(dataclasses.replace(sweep, model=None) if sweep.model == "identified" else sweep)
        sweep, thresholds = _prepare(sweep, out, quiet)
    else:
        model = held.get("model")
        model = None if model is None else str((out / model).resolve())   # relative to the folder, or absolute
        sweep, thresholds = dataclasses.replace(sweep, model=model), held["thresholds"]
        check_sweep(sweep)
    total = sweep.runs if limit is None else min(limit, sweep.runs)
    saved = read_rows(out)
    have = set(saved["index"].tolist()) if saved else set()
    todo = [i for i in range(total) if i not in have]
    writer = _Writer(out, sweep)
    engine = "dask" if client is not None else "process pool"
    if client is not None:
        workers = max(1, sum(client.nthreads().values()))
    t0, last, done, started = time.perf_counter(), [0.0], 0, []
    try:
        for row in _execute(sweep, thresholds, todo, client, workers, started):
            writer.add(row)
            done += 1
            _progress(done, len(todo), t0, quiet, last)
    except KeyboardInterrupt:
        writer.flush()
        raise SweepInterrupted(f"sweep '{sweep.name}' interrupted after {done} of {len(todo)} runs; the rows are "
                               f"saved in {out}: the same command resumes it") from None
    writer.flush()
    rows = read_rows(out)
    if len(rows.get("index", [])) >= total:
        writer.compact()
    failed = int(sum(1 for e in rows.get("error", []) if e))
    return SweepRun(out, sweep.runs, done, len(rows.get("index", [])), failed, time.perf_counter() - t0, engine,
                    workers, (started[0] - t0) if started else 0.0)


def _execute(sweep: Sweep, thresholds: dict, todo: list, client, workers: int, started: list):
    """Rows of the runs ``todo`` as they finish: in this process (one worker), a process pool, or Dask; the time the
    workers were ready is appended to ``started``."""
    if not todo:
        return
    if client is not None:
        from distributed import as_completed as dask_completed

        client.run(_warm_dask_worker, sweep, thresholds)
        sw, th = client.scatter([sweep, thresholds], broadcast=True)
        started.append(time.perf_counter())
        futures = [client.submit(evaluate_run, sw, th, i, pure=False) for i in todo]
        try:
            for fut in dask_completed(futures):
                yield fut.result()
        finally:
            client.cancel(futures)
        return
    if workers == 1:
        started.append(time.perf_counter())
        for i in todo:
            yield evaluate_run(sweep, thresholds, i)
        return
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"), initializer=_init_worker,
                             initargs=(sweep, thresholds)) as pool:
        with _one_thread_children():
            try:
                for fut in [pool.submit(_ready) for _ in range(workers)]:
                    fut.result()
            except (BrokenProcessPool, RuntimeError) as exc:
                raise NsmoError(f"the sweep's worker processes did not start ({type(exc).__name__}): a script that "
                                "runs a sweep must do so under `if __name__ == \"__main__\":`, since each worker is a "
                                "fresh interpreter that imports the script (examples/sweep_detection.py)") from None
        started.append(time.perf_counter())
        futures = [pool.submit(_pool_task, i) for i in todo]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()
