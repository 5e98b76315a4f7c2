r"""Switching functions for the sliding mode observer (eq. 14) and controller (eq. 30).

``"sign"`` is the paper's :math:`\operatorname{sgn}(s)`, applied at the sample
rate (the value is held between evaluations, which is what a digital
implementation of eqs. 14 and 30 does). The continuous alternatives replace it
inside a boundary layer of half-width :math:`\varepsilon` (in the units of s):

* ``"sat"``: :math:`\operatorname{sat}(s/\varepsilon)`, linear inside the layer, ±1 outside;
* ``"tanh"``: :math:`\tanh(s/\varepsilon)`, smooth everywhere.

Both tend to ``"sign"`` as :math:`\varepsilon \to 0`; inside the layer the
switching term is a high-gain linear feedback of gain :math:`\rho/\varepsilon`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .errors import ConfigError

__all__ = ["SWITCHING_FUNCTIONS", "switching_function"]

SWITCHING_FUNCTIONS = ("sign", "sat", "tanh")


def switching_function(kind: str, boundary_layer: float) -> Callable[[np.ndarray], np.ndarray]:
    """Return the vectorized switching function ``kind`` with layer half-width ``boundary_layer``."""
    if kind == "sign":
        return np.sign
    if kind not in SWITCHING_FUNCTIONS:
        raise ConfigError("gains", "switching", kind, "one of " + ", ".join(repr(k) for k in SWITCHING_FUNCTIONS))
    if not np.isfinite(boundary_layer) or boundary_layer <= 0:
        raise ConfigError("gains", "boundary_layer", boundary_layer, f"a positive width for switching '{kind}'")
    inv = 1.0 / boundary_layer
    if kind == "sat":
        return lambda s: np.minimum(np.maximum(s * inv, -1.0), 1.0)
    return lambda s: np.tanh(s * inv)
