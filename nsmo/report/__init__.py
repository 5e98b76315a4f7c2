"""Reports of runs: metrics, the paper's figures, meshcat replays, benchmarks, and experiment output folders.

* :mod:`~nsmo.report.metrics` — detection, false alarms, estimation and tracking errors;
* :mod:`~nsmo.report.plots` — Figs. 3–7;
* :mod:`~nsmo.report.viz` — meshcat: live viewer and self-contained HTML replay;
* :mod:`~nsmo.report.experiment` — a scenario run protected and unprotected, written to a folder;
* :mod:`~nsmo.report.bench` — speed and detection-quality benchmarks (``nsmo bench``);
* :mod:`~nsmo.report.estimate`, :mod:`~nsmo.report.identification`, :mod:`~nsmo.report.calibration`,
  :mod:`~nsmo.report.drive`, :mod:`~nsmo.report.design`, :mod:`~nsmo.report.robot` — the text and files of the
  commands of those names.

Submodules are imported on first use (``nsmo.report.viz`` after ``import nsmo``; matplotlib and meshcat are
loaded only when needed).
"""

_MODULES = ("metrics", "plots", "viz", "experiment", "bench", "estimate", "identification", "calibration", "drive", "folder",
            "design", "robot")


def __getattr__(name):
    if name in _MODULES:
        import importlib

        return importlib.import_module(f"nsmo.report.{name}")
    raise AttributeError(f"module 'nsmo.report' has no attribute {name!r}")
