r"""Switching functions for the sliding mode observer (eq. 14) and controller (eq. 30).

``"sign"`` is the paper's :math:`\operatorname{sgn}(s)`, applied at the sample
rate (the value is held between evaluations, which is what a digital
implementation of eqs. 14 and 30 does). The continuous alternatives replace it
inside a boundary layer of half-width :math:`\varepsilon` (in the units of s):

* ``"sat"``: :math:`\operatorname{sat}(s/\varepsilon)`, linear inside the layer, ±1 outside;
* ``"tanh"``: :math:`\tanh(s/\varepsilon)`, smooth everywhere.

Both tend to ``"sign"`` as :math:`\varepsilon \to 0`; inside the layer the
switching term is a high-gain linear feedback of gain :math:`\rho/\varepsilon`.
They are evaluated inside the compiled step kernels (the observer's and the controller's ``_kernels``), which
take the code and :math:`1/\varepsilon` returned by :func:`switching_code`.
"""

from __future__ import annotations

import numpy as np

from .errors import ConfigError

__all__ = ["SWITCHING_FUNCTIONS", "switching_code"]

SWITCHING_FUNCTIONS = ("sign", "sat", "tanh")


def switching_code(kind: str, boundary_layer: float) -> tuple[int, float]:
    """Check a switching choice; return (kernel code, 1/ε) (1/ε = 1 for ``"sign"``)."""
    if kind not in SWITCHING_FUNCTIONS:
        raise ConfigError("gains", "switching", kind, "one of " + ", ".join(repr(k) for k in SWITCHING_FUNCTIONS))
    if kind == "sign":
        return 0, 1.0
    if not np.isfinite(boundary_layer) or boundary_layer <= 0:
        raise ConfigError("gains", "boundary_layer", boundary_layer, f"a positive width for switching '{kind}'")
    return SWITCHING_FUNCTIONS.index(kind), 1.0 / boundary_layer
