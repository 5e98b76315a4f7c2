"""Control: the sliding mode controller (eqs. 24–30), the protective reaction (Section III.C) and the fused cycle.

* :mod:`~nsmo.control.controller` — :class:`SlidingModeController`;
* :mod:`~nsmo.control.protection` — :class:`ProtectionParams`, :class:`DisturbanceFlag` (Fig. 5),
  :class:`Protection` (Strategies 1 and 2, Table I, the return);
* :mod:`~nsmo.control.cycle` — :class:`ControlCycle`, one call per control period;
* ``_kernels`` — their compiled inner loops.
"""

from .controller import SlidingModeController
from .cycle import ControlCycle
from .protection import DisturbanceFlag, Protection, ProtectionOutput, ProtectionParams

__all__ = ["ControlCycle", "DisturbanceFlag", "Protection", "ProtectionOutput", "ProtectionParams",
           "SlidingModeController"]
