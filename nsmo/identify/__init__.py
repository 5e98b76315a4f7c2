"""Identification of a real arm's dynamics from recorded data, for a model the observer can trust.

* :mod:`~nsmo.identify.regressor` — τ = Y(q, q̇, q̈) π with Pinocchio's joint-torque regressor,
  rotor inertia, friction and offsets; base parameters by pivoted QR;
* :mod:`~nsmo.identify.data` — filtering, differentiation and decimation of a log;
* :mod:`~nsmo.identify.fit` — OLS, WLS and physically consistent (SDP) estimates, payload mode, the Coulomb
  term's velocity and the stick–slip law's lead chosen from the data;
* :mod:`~nsmo.identify.excite` — optimized excitation trajectories (Swevers et al. 1997);
* :mod:`~nsmo.identify.drive` — drive gains from a known load.
"""

from .data import Samples, samples_from_log
from .drive import DriveGains, identify_drive_gains
from .fit import (
           METHODS,
           Identification,
           fit_coulomb_velocity,
           fit_stick_slip,
           identify,
           identify_arm,
           identify_payload,
           stack_samples,
)
from .regressor import (
           BaseParameters,
           base_parameters,
           parameter_names,
           pseudo_inertia,
           regressor,
           standard_parameters,
)

__all__ = ["METHODS", "BaseParameters", "DriveGains", "Identification", "Samples", "base_parameters",
           "fit_coulomb_velocity", "fit_stick_slip", "identify", "identify_arm", "identify_drive_gains",
           "identify_payload", "parameter_names",
           "pseudo_inertia", "regressor", "samples_from_log", "stack_samples", "standard_parameters"]
