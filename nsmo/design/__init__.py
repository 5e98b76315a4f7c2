r"""Design of the observer and controller gains (paper Sections III.A–B, Appendices I–II).

Plain functions on numpy arrays, in the style of ``python-control``:

* :mod:`~nsmo.design.descriptor` — the descriptor form (eqs. 3, 8–11);
* :mod:`~nsmo.design.gains` — :class:`ObserverGains`, :class:`ControllerGains` and the
  paper's Section IV presets;
* :mod:`~nsmo.design.placement` — :func:`lemma1_gain` (Lemma 1, eqs. 44–45),
  :func:`place_observer`, :func:`observer_poles`, :func:`check_observer`,
  :func:`place_controller` (eq. 27);
* :mod:`~nsmo.design.lmi` — :func:`appendix1_lmi` (eqs. 40–42), :func:`theorem1_feasible`,
  :func:`certify_gamma` (Theorem 1), :func:`hinf_norm`;
* :mod:`~nsmo.design.lipschitz` — :func:`lipschitz_constant` (γ of eq. 4);
* :mod:`~nsmo.design.recommended` — :func:`design_observer`, :func:`design_controller`,
  :func:`design_report`: the recommended designs for any robot.
"""

from .descriptor import Descriptor, descriptor_form, state_space
from .gains import ControllerGains, ObserverGains, controller_injection_gain
from .lipschitz import LipschitzEstimate, lipschitz_constant
from .lmi import LmiResult, appendix1_lmi, certify_gamma, hinf_norm, theorem1_feasible
from .placement import (
    check_observer,
    lemma1_gain,
    observer_poles,
    place_controller,
    place_observer,
)
from .recommended import (
    LAYER_GAIN_RATIO,
    RATE_CAP,
    RATE_LIMIT,
    design_controller,
    design_observer,
    design_report,
)

__all__ = [
    "ControllerGains",
    "Descriptor",
    "LAYER_GAIN_RATIO",
    "LipschitzEstimate",
    "LmiResult",
    "ObserverGains",
    "RATE_CAP",
    "RATE_LIMIT",
    "appendix1_lmi",
    "certify_gamma",
    "check_observer",
    "controller_injection_gain",
    "descriptor_form",
    "design_controller",
    "design_observer",
    "design_report",
    "hinf_norm",
    "lemma1_gain",
    "lipschitz_constant",
    "observer_poles",
    "place_controller",
    "place_observer",
    "state_space",
    "theorem1_feasible",
]
