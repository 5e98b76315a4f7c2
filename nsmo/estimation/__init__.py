"""Estimation from joint encoders: the sliding mode observer (eqs. 12–18) and two baselines, the momentum observer and
a disturbance Kalman filter.

* :mod:`~nsmo.estimation.observer` — :class:`SlidingModeObserver`, :class:`Estimate`;
* :mod:`~nsmo.estimation.momentum` — :class:`MomentumObserver` (De Luca's residual);
* :mod:`~nsmo.estimation.kalman` — :class:`DisturbanceKalmanFilter` (after Wahrburg et al. 2018);
* ``_kernels`` — their compiled inner loops.
"""

from .kalman import DisturbanceKalmanFilter
from .momentum import MomentumObserver
from .observer import Estimate, SlidingModeObserver, discretize_foh

__all__ = ["DisturbanceKalmanFilter", "Estimate", "MomentumObserver", "SlidingModeObserver", "discretize_foh"]
