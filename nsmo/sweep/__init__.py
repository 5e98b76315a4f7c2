"""Monte Carlo sweeps: thousands of simulated collisions, three observers judged on identical readings.

* :mod:`~nsmo.sweep.spec` — :func:`load_sweep`, :class:`Sweep` (the sweep file: base scenario, event, grid,
  random draws; run i reproducible from the file and i alone);
* :mod:`~nsmo.sweep.evaluate` — :func:`evaluate_run` (one run's row), :func:`calibrate_observers`, :func:`replay`,
  :func:`build_scenario` (a run's scenario), :func:`observer_flags` and :func:`contact_interval` (what isolation
  fits);
* :mod:`~nsmo.sweep.engine` — :func:`run_sweep` on a local process pool or a Dask cluster, into a folder that
  resumes.

The reports of a sweep's rows (and :func:`nsmo.report.sweep.read_rows`) are in :mod:`nsmo.report.sweep`.
"""

from .engine import SweepInterrupted, SweepRun, run_sweep
from .evaluate import build_scenario, calibrate_observers, contact_interval, evaluate_run, observer_flags, replay
from .spec import OBSERVERS, Sweep, bundled_sweeps, load_sweep, sweep_listing

__all__ = ["OBSERVERS", "Sweep", "SweepInterrupted", "SweepRun", "build_scenario", "bundled_sweeps",
           "calibrate_observers", "contact_interval", "evaluate_run", "load_sweep", "observer_flags", "replay",
           "run_sweep", "sweep_listing"]
