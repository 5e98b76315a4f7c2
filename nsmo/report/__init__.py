"""Reports of runs: metrics, the paper's figures, meshcat replays, benchmarks, and experiment output folders.

* :mod:`~nsmo.report.metrics` — detection, false alarms, estimation and tracking errors;
* :mod:`~nsmo.report.plots` — Figs. 3–7;
* :mod:`~nsmo.report.viz` — meshcat: live viewer and self-contained HTML replay;
* :mod:`~nsmo.report.experiment` — a scenario run protected and unprotected, written to a folder;
* :mod:`~nsmo.report.bench` — speed and detection-quality benchmarks (``nsmo bench``).

Submodules are imported on use (matplotlib and meshcat are loaded only when needed).
"""
