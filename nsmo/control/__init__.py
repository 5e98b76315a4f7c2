"""Control: the sliding mode controller (eqs. 24–30), the protective reaction (Section III.C) and the fused cycle.

* :mod:`~nsmo.control.controller` — :class:`SlidingModeController`;
* :mod:`~nsmo.control.reaction` — :class:`Protection` (Strategies 1 and 2, Table I, the return), on the flags of
  :mod:`nsmo.detect`;
* :mod:`~nsmo.control.safety` — :class:`~nsmo.control.safety.SafetyReaction` (stop categories, retract, float,
  admittance);
* :mod:`~nsmo.control.cycle` — :class:`ControlCycle`, one call per control period;
* ``_kernels`` — their compiled inner loops.
"""

from .controller import SlidingModeController
from .cycle import ControlCycle
from .reaction import MODE_CODES, MODES, Protection, ProtectionOutput

__all__ = ["ControlCycle", "MODES", "MODE_CODES", "Protection", "ProtectionOutput", "SlidingModeController"]
