r"""From a recorded log to identification samples (q, q̇, q̈, τ): zero-phase filtering, differentiation, decimation.

Positions and torques go through the same zero-phase Butterworth low-pass filter
(``scipy.signal.filtfilt``: order 4, cutoff by default min(20 Hz, rate/10)), so τ and the
filtered motion stay in phase; q̇ and q̈ are central differences of the filtered q (or the
filtered logged velocity when the log has one). The first and last few filter time
constants are cut off (filtfilt's edge transients), then the samples are decimated to about
ten times the cutoff: the regressor's rows gain nothing from more, and the fit is faster.
The samples keep the logged velocity at the log's own rate, unfiltered, and the filter's
settings, so that a term nonlinear in the motion (the stick–slip law,
:func:`nsmo.identify.regressor.stick_slip`) can be evaluated before the filter, as the torque it explains was.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._signal import default_cutoff, lowpass
from ..errors import LogError

__all__ = ["Samples", "samples_from_log"]


@dataclass
class Samples:
    """Identification samples of one log: arrays (m, n), the source and the processing applied.

    ``v_log`` is the log's own velocity at its ``rate`` (unfiltered; ``None`` when the log has none), ``window`` the
    slice of the log's rows the samples are, and ``order`` the filter's: :func:`resample` filters and picks any
    signal at the log's rate as ``q``, ``v`` and ``tau`` were."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    t: np.ndarray
    source: str
    cutoff_hz: float
    step: int
    v_log: np.ndarray | None = None
    rate: float | None = None
    window: slice | None = None
    order: int = 4

    def __len__(self) -> int:
        return self.q.shape[0]

    def resample(self, x: np.ndarray) -> np.ndarray:
        """A signal at the log's rate, (len(log), n), filtered and picked as the samples were: (len(self), n)."""
        if self.rate is None or self.window is None:
            raise LogError(self.source, "these samples keep no log-rate data (made without samples_from_log)")
        return lowpass(x, self.rate, self.cutoff_hz, self.order)[self.window]


def samples_from_log(log, *, cutoff: float | None = None, order: int = 4, decimate: int | None = None) -> Samples:
    """Filter, differentiate, trim and decimate a log fitted to the robot (uniform time stamps).

    Args:
        log: A :class:`nsmo.io.JointLog` from :func:`nsmo.io.prepare_log`.
        cutoff: Low-pass cutoff, Hz (default min(20, rate/10)).
        order: Butterworth order.
        decimate: Keep every k-th sample (default: the rate over ten times the cutoff).

    Raises:
        LogError: A cutoff at or above the Nyquist rate, or a log too short for the filter.
    """
    fs = log.rate
    fc = default_cutoff(fs) if cutoff is None else float(cutoff)
    if not 0 < fc < fs / 2:
        raise LogError(log.source, f"cutoff {fc:g} Hz: expected a frequency in (0, {fs / 2:g}) Hz (half the rate)")
    trim = int(np.ceil(3.0 * fs / fc))                      # a few time constants of the filter at each end
    if len(log) <= 2 * trim + 3 * (order + 1):
        raise LogError(log.source, f"{len(log)} samples at {fs:g} Hz: too short to filter at {fc:g} Hz "
                                   f"(needs more than {2 * trim + 3 * (order + 1)})")
    dt = log.period
    q = lowpass(log.q, fs, fc, order)
    v = lowpass(log.v, fs, fc, order) if log.v is not None else np.gradient(q, dt, axis=0)
    acc = np.gradient(v, dt, axis=0)
    tau = lowpass(log.tau, fs, fc, order)
    k = max(1, int(fs // (10 * fc))) if decimate is None else int(decimate)
    sel = slice(trim, len(log) - trim, k)
    return Samples(q[sel], v[sel], acc[sel], tau[sel], log.t[sel], log.source, fc, k,
                   None if log.v is None else np.asarray(log.v, dtype=float), fs, sel, order)
