"""Estimation from joint encoders: the sliding mode observer (eqs. 12–18) and the momentum-observer baseline.

* :mod:`~nsmo.estimation.observer` — :class:`SlidingModeObserver`, :class:`Estimate`;
* :mod:`~nsmo.estimation.momentum` — :class:`MomentumObserver` (De Luca's residual);
* ``_kernels`` — their compiled inner loops.
"""

from .momentum import MomentumObserver
from .observer import Estimate, SlidingModeObserver, discretize_foh

__all__ = ["Estimate", "MomentumObserver", "SlidingModeObserver", "discretize_foh"]
