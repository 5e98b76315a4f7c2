"""Simulation: the true plant, its environment, scenario files and scenario runs.

* :mod:`~nsmo.sim.plant` — :class:`Plant` (RK4 of eq. 1 with τ = u + τ_d), :func:`quantize`,
  :func:`drive_open_loop`;
* :mod:`~nsmo.sim.environment` — ropes, balls, torque events and unmodelled friction;
* :mod:`~nsmo.sim.reference` — the nominal :class:`Reference` trajectory;
* :mod:`~nsmo.sim.scenario` — :func:`load_scenario` (TOML files, bundled ones in ``scenarios/``);
* :mod:`~nsmo.sim.run` — :func:`run_scenario`, :class:`RunLog`;
* :mod:`~nsmo.sim.experiment` — :func:`run_experiment`: a scenario protected and unprotected;
* ``_kernels`` — their compiled inner loops.
"""

from .experiment import Experiment, run_experiment
from .plant import Plant, drive_open_loop, quantize
from .reference import Reference
from .run import RunLog, run_scenario
from .scenario import Scenario, bundled_scenarios, load_scenario

__all__ = ["Experiment", "Plant", "Reference", "RunLog", "Scenario", "bundled_scenarios", "drive_open_loop",
           "load_scenario", "quantize", "run_experiment", "run_scenario"]
