"""A scenario run twice, with and without the protective reaction, on the same events, gains and readings' seed.

:func:`run_experiment` returns both :class:`~nsmo.sim.run.RunLog` s; :mod:`nsmo.report.experiment` computes the
metrics and writes the folder ``nsmo run`` leaves.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

from .._progress import Progress
from .run import RunLog, run_scenario

__all__ = ["Experiment", "run_experiment"]


class Experiment(NamedTuple):
    """The two runs of a scenario: with the reaction (``protected``) and with flags only (``unprotected``)."""

    protected: RunLog
    unprotected: RunLog


def run_experiment(scenario, *, quiet: bool = True) -> Experiment:
    """Run ``scenario`` protected and unprotected (each run's progress on stderr unless ``quiet``).

    A scenario without events whose protected run never raised a flag is run once: the reaction acts only on a flag,
    so the unprotected run would be the same sample for sample (same plant, gains and readings' seed)."""
    protected = run_scenario(scenario, protected=True, progress=Progress("protected run", quiet=quiet))
    if not scenario.events and not protected.flags.any():
        return Experiment(protected, dataclasses.replace(protected, protected=False))
    unprotected = run_scenario(scenario, protected=False, progress=Progress("unprotected run", quiet=quiet))
    return Experiment(protected, unprotected)
