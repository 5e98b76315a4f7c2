"""Detection: the flag and its thresholds, their calibration, and the observer and flags offline over a log.

Between the observers (:mod:`nsmo.estimation`) and the reaction (:mod:`nsmo.control`):

* :mod:`~nsmo.detect.params` — :class:`ProtectionParams`, the one validated record of a ``[protection]``
  table (the flag's thresholds and the reaction's settings);
* :mod:`~nsmo.detect.flag` — :class:`DisturbanceFlag` (Fig. 5, static, dynamic or centred thresholds) and
  :func:`flag_record`, the flag over a whole record;
* :mod:`~nsmo.detect.offline` — :func:`estimate_log`: the observer and the flag over a recorded log
  (``nsmo estimate``);
* :mod:`~nsmo.detect.calibration` — :func:`calibrate`: thresholds from contact-free logs (``nsmo calibrate``);
* :mod:`~nsmo.detect.provenance` — the robot and observer a thresholds file was calibrated for, checked on use;
* ``_kernels`` — the flag's compiled loops.
"""

from .calibration import Calibration, calibrate, false_alarm_seconds
from .flag import DisturbanceFlag, FlagRecord, flag_record, lag_factor
from .offline import LogEstimate, estimate_log, motion_acceleration
from .params import PROTECTION_KEYS, REACTIONS, ProtectionParams
from .provenance import calibration_record, check_thresholds

__all__ = ["Calibration", "DisturbanceFlag", "FlagRecord", "LogEstimate", "PROTECTION_KEYS", "REACTIONS", "ProtectionParams",
           "calibrate", "calibration_record", "check_thresholds", "estimate_log", "false_alarm_seconds", "flag_record",
           "lag_factor", "motion_acceleration"]
