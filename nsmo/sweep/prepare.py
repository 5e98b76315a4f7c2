"""A sweep's model as the bring-up makes it: the plant identified from a simulated excitation (docs/bringup.md).

With ``model = "identified"`` in a sweep file, the base scenario's simulated arm (its ``[plant]``: heavier links, a
payload, rotor inertia, friction the URDF lacks) runs a 30 s Swevers excitation (Swevers et al. 1997;
:func:`nsmo.identify.excite.excite`, 5 harmonics about the scenario's q0), and the physically consistent
identification of Wensing et al. 2017 (:func:`nsmo.identify.identify`, ``method="consistent"``) gives the URDF the
observers and the controller use; the thresholds are then calibrated with it (:func:`nsmo.sweep.calibrate_observers`).
What ``python benchmarks/bringup.py`` does for the bundled ``ur5-model-error``, done once per sweep folder.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..identify import identify, samples_from_log
from ..identify.excite import excite
from ..identify.export import write_model
from ..report.experiment import run_log
from ..sim import Reference, run_scenario
from .spec import Sweep

__all__ = ["EXCITATION_S", "identified_model", "identify_plant"]

#: The excitation's length, s (as the bring-up's).
EXCITATION_S = 30.0


def identify_plant(scenario, folder: Path) -> Path:
    """The URDF identified from ``scenario``'s simulated arm (a 30 s excitation about its q0, the consistent
    identification), written to ``folder``; the scenario's own model is the prior."""
    robot = scenario.robot
    traj, _ = excite(robot, EXCITATION_S, harmonics=5, q0=scenario.q0, iterations=40)
    sc = scenario.replace(reference=Reference("fourier", series=traj), q0=scenario.q0.copy(), events=(),
                          duration=EXCITATION_S, protection=scenario.protection.replace(strategy=0))
    log = run_log(run_scenario(sc, protected=False), robot.joint_names)
    ident = identify(robot, [samples_from_log(log)], method="consistent")
    folder.mkdir(parents=True, exist_ok=True)
    urdf, _ = write_model(robot, ident, folder, f"{robot.name}_identified")
    return Path(urdf).resolve()


def identified_model(sweep: Sweep, folder: Path, base_scenario) -> Sweep:
    """The sweep with ``model`` the URDF identified from its base scenario's plant, written to ``folder``."""
    return dataclasses.replace(sweep, model=str(identify_plant(base_scenario, folder)))
