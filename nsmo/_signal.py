"""Signal helpers two stages share: the zero-phase low-pass of logged signals, and flagged intervals.

* :func:`lowpass` — a zero-phase Butterworth low-pass (``scipy.signal.filtfilt``), so that filtered
  positions and torques stay in phase (identification, :mod:`nsmo.identify.data`; the acceleration that
  stands in for q̈_d offline, :mod:`nsmo.detect.offline`).
* :func:`intervals` — the [start, end) index ranges where a boolean series is true.
"""

from __future__ import annotations

import numpy as np

__all__ = ["default_cutoff", "intervals", "lowpass"]


def default_cutoff(rate: float) -> float:
    """The low-pass cutoff nsmo uses on logs unless told otherwise: min(20 Hz, a tenth of the rate)."""
    return min(20.0, rate / 10.0)


def lowpass(x: np.ndarray, rate: float, cutoff: float, order: int = 4) -> np.ndarray:
    """x (samples along axis 0) through a zero-phase Butterworth low-pass of this order and cutoff (Hz)."""
    from scipy import signal

    b, a = signal.butter(order, cutoff / (rate / 2))
    return signal.filtfilt(b, a, x, axis=0)


def intervals(mask) -> list[tuple[int, int]]:
    """The [start, end) index ranges where the boolean series ``mask`` is true, in order."""
    f = np.asarray(mask, dtype=np.int8)
    edges = np.diff(np.concatenate([[0], f, [0]]))
    return list(zip(np.nonzero(edges == 1)[0].tolist(), np.nonzero(edges == -1)[0].tolist()))
