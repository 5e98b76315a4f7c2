r"""Fig. 5's strong/weak flag per joint, with static, dynamic or centred thresholds (not all in the paper).

Per joint, *strong* when :math:`|\hat\tau_{d,i}| > \tau_{s,i}` (Fig. 5's flag), with a debounce time
before it rises and a hysteresis band and hold time before it falls. The threshold may move with the
motion (not in the paper):
:math:`\tau_{s,i}(t) = \min(\tau_{0,i} + c_{v,i}|\dot{\hat q}_i| + c_{a,i}|\ddot q_{d,i}| + c_{u,i}|u_i|, \tau_{cap,i})`,
so that the residual model error of fast motions raises no alarm while a slow motion still detects a
light touch (state-dependent thresholds as in Cao et al. 2019), and be centred: the flag compares
:math:`|\hat\tau_{d,i} - b_i(t)|` with it,
:math:`b_i(t) = b_{0,i} + b_{c,i}\tanh(\dot{\hat q}_i/v_b) + b_{v,i}\,\mathrm{sat}(\dot{\hat q}_i, v_{max,i})`,
the offset and friction the model still gets wrong (``nsmo calibrate`` fits all of them). With every
coefficient 0 (the default) it is the paper's constant τ_s.

A second level (not in the paper; the idea behind libfranka's separate contact and collision thresholds): a change
detector, strong also when :math:`|\hat\tau_{d,i} - b_i| - \beta_i > \tau_{c,i}`: what the disturbance's magnitude
gained on a baseline β_i, a first-order lag of :math:`|\hat\tau_{d,i} - b_i|` (time constant T_β). A push adds to
the torque a held arm bears; a slip its own controller causes (an integral action hunting against static friction)
lets that torque go, and the magnitude falls, even where τ̂_d flips sign. The baseline follows slow changes while the
joint is not flagged, stands frozen while it is (for at most ``baseline_hold`` s, then learns the offset a push left
behind). It watches an arm at rest: it arms once every joint has been slower than ``rest_speed`` and its reference
acceleration below ``rest_accel`` for ``rest_time`` (and restarts from τ̂_d there), since static friction makes
τ̂_d jump where a motion breaks away or comes to rest, as fast as any push (a stuck joint's τ̂_d mirrors every change
of its command). It catches a fast rise far below the absolute band, which still flags a quasi-static clamp. It
cannot see a disturbance that rises slower than about τ_c/T_β (N m/s): the baseline follows it, lagging a ramp of rate r by
r·T_β (``tests/detect/test_change.py`` shows both).

:meth:`DisturbanceFlag.update` advances it one sample (the control loop); :func:`flag_record` runs it over a
whole record of estimates (the offline estimate of a log and calibration's false-alarm count), in one compiled
loop that gives the same flags.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._checks import positive_scalar
from ..errors import InputError
from . import _kernels

__all__ = ["DisturbanceFlag", "FlagRecord", "flag_record", "lag_factor"]

_F64 = np.dtype(np.float64)


def lag_factor(lag: float, dt: float) -> float:
    """α = 1 − e^{−dt/T} of a first-order lag of time constant T ≥ 0 sampled every dt (1: no lag, T = 0)."""
    if not (np.isfinite(lag) and lag >= 0):
        raise InputError("b_lag", f"expected a finite non-negative time constant in s, got {lag!r}")
    return 1.0 - float(np.exp(-dt / lag)) if lag > 0 else 1.0


class DisturbanceFlag:
    """Fig. 5's strong/weak flag per joint, with debounce, hysteresis and hold time, and an optional
    dynamic threshold τ_s,i(t) = min(τ_0,i + c_v,i |q̂̇_i| + c_a,i |q̈_d,i| + c_u,i |u_i|, τ_cap,i), optionally
    centred: the flag compares |τ̂_d,i − b_i(t)| with it, b_i(t) = b_0,i + b_c,i tanh(q̂̇_i / v_b)
    + b_v,i sat(q̂̇_i, v_max,i) through three first-order lags T_b (the hysteresis and the hold act on the
    moving threshold)."""

    def __init__(self, tau_s: np.ndarray, dt: float, *, debounce: float = 0.0, hysteresis: float = 0.2,
                 hold: float = 0.05, c_v=None, c_a=None, c_u=None, tau_cap=None, b_0=None, b_c=None, b_v=None,
                 b_velocity: float = 0.01, b_vmax=None, b_lag=None, tau_c=None, baseline_time: float = 1.0,
                 baseline_hold: float = 1.0, rest_speed: float = 0.01, rest_accel: float = 0.05,
                 rest_time: float = 0.5):
        self.tau_s = np.asarray(tau_s, dtype=float)
        n = len(self.tau_s)
        self.release = (1.0 - hysteresis) * self.tau_s
        self.dt = dt = positive_scalar(dt, "dt")
        self._freeze_steps = int(round(positive_scalar(baseline_hold, "baseline_hold", allow_zero=True) / dt))
        self._arm_steps = int(round(positive_scalar(rest_time, "rest_time", allow_zero=True) / dt))
        self.flags = np.zeros(n, dtype=bool)
        self.any = False
        # thresholds, release levels, centres, the centre's lags, the change detector's baseline (NaN: not started)
        self._F = np.vstack([self.tau_s, self.release, np.zeros((3, n)), np.full(n, np.nan), np.zeros(n)])
        # samples above a threshold, flagged, baseline frozen, at rest; the debounce and the hold in samples
        self._I = np.zeros((6, n), dtype=np.int64)
        self._I[4], self._I[5] = int(round(debounce / dt)), int(round(hold / dt))

        def row(c, default=0.0):
            return np.full(n, default) if c is None else np.broadcast_to(np.asarray(c, dtype=float), (n,))

        coef = [row(c) for c in (c_v, c_a, c_u, b_0, b_c, b_v)]
        self.dynamic = any(c.any() for c in coef)
        self.change = tau_c is not None and bool(np.isfinite(row(tau_c, np.inf)).any())
        if not self.change:
            self._arm_steps = -1                      # no change detector: the kernel's plain band
        self._C = np.vstack([self.tau_s, *coef[:3], row(tau_cap, np.inf), *coef[3:],
                             np.full(n, 1.0 / positive_scalar(b_velocity, "b_velocity")), row(b_vmax, np.inf),
                             [lag_factor(T, dt) for T in row(b_lag)], row(tau_c, np.inf),
                             np.full(n, lag_factor(positive_scalar(baseline_time, "baseline_time"), dt)),
                             np.full(n, positive_scalar(rest_speed, "rest_speed")),
                             np.full(n, positive_scalar(rest_accel, "rest_accel"))])
        self._keep = 1.0 - hysteresis
        self._zero = np.zeros(n)
        _kernels.warm_up()

    @property
    def threshold(self) -> np.ndarray:
        """This sample's thresholds τ_s,i(t) (a view)."""
        return self._F[0]

    @property
    def centre(self) -> np.ndarray:
        """This sample's band centres b_i(t) (a view; zero but for a centred dynamic threshold)."""
        return self._F[2]

    @property
    def baseline(self) -> np.ndarray:
        """The change detector's baseline β_i, a lag of |τ̂_d,i − b_i| (a view; NaN before the first sample)."""
        return self._F[5]

    def update(self, tau_hat: np.ndarray, v=None, a=None, u=None) -> np.ndarray:
        """Advance one sample; returns the boolean flags (a view: copy it to keep it).

        ``v`` (q̂̇), ``a`` (q̈_d) and ``u`` (the last torque) move a dynamic threshold; they are
        ignored (and may be omitted) when every coefficient is zero.
        """
        if self.dynamic:
            z = self._zero
            _kernels.moving_threshold(self._F, self._C, z if v is None else v, z if a is None else a,
                                      z if u is None else u, self._keep)
        if type(tau_hat) is not np.ndarray or tau_hat.dtype is not _F64:
            tau_hat = np.asarray(tau_hat, dtype=float)
        if self._arm_steps < 0:                     # the band alone: the loop's path without a change detector
            self.any = _kernels.band_step(tau_hat, self._F, self.flags, self._I)
            return self.flags
        z = self._zero
        self.any = _kernels.flag_step(tau_hat, z if v is None else v, z if a is None else a, self._F, self._C,
                                      self.flags, self._I, self._keep,
                                      self._freeze_steps, self._arm_steps)
        return self.flags

    def reset(self) -> None:
        """Every flag down and every state as constructed (a new run), in place: :attr:`buffers` stay the arrays."""
        F = self._F
        F[0], F[1], F[2:5], F[5], F[6] = self.tau_s, self.release, 0.0, np.nan, 0.0
        self._I[:4] = 0
        self.flags[:] = False
        self.any = False

    @property
    def band_only(self) -> bool:
        """Whether the flag is Fig. 5's band alone (static thresholds, no change detector): a sample is then
        ``band_step`` on :attr:`buffers` (what :class:`nsmo.ControlCycle` fuses with the observer's kernels)."""
        return not self.dynamic and self._arm_steps < 0

    @property
    def buffers(self) -> tuple:
        """(F, flags, I): the arrays ``band_step`` works on (layouts in :mod:`nsmo.detect._kernels`); written into,
        they change the flag."""
        return self._F, self.flags, self._I

    def run(self, tau_hat, v, a, u, out_flags, out_threshold, out_centre, out_deviation) -> None:
        """:meth:`update` over a record (contiguous float (m, n) arrays), the results in the ``out_`` arrays;
        see :func:`flag_record`."""
        _kernels.flag_series(tau_hat, v, a, u, self._F, self._C, self.flags, self._I, self._keep,
                             self._freeze_steps, self._arm_steps, self.dynamic,
                             out_flags, out_threshold, out_centre, out_deviation)
        self.any = bool(self.flags.any())


class FlagRecord(NamedTuple):
    """What :func:`flag_record` returns: per sample (m, n) the flags, the threshold τ_s(t), the centre b(t) and what
    the change detector compares with τ_c, |τ̂_d − b| − β floored at 0 (−1 while it is not armed)."""

    flags: np.ndarray
    threshold: np.ndarray
    centre: np.ndarray
    deviation: np.ndarray


def flag_record(flag: DisturbanceFlag, tau_d_hat, v_hat, acc, u_last) -> FlagRecord:
    """Run ``flag`` (from its current state) over a record of m samples, as m calls of
    :meth:`DisturbanceFlag.update` would.

    Args:
        flag: The flag; its state is advanced.
        tau_d_hat, v_hat: τ̂_d and q̂̇ per sample (m, n).
        acc: q̈_d per sample (m, n), for a dynamic threshold's c_a term (offline: the logged motion's q̈).
        u_last: The torque of the last period at each sample (m, n), for the c_u term.
    """
    arrays = [np.ascontiguousarray(x, dtype=float) for x in (tau_d_hat, v_hat, acc, u_last)]
    m, n = arrays[0].shape
    if any(a.shape != (m, n) for a in arrays) or n != flag.flags.shape[0]:
        raise InputError("flag_record", f"expected four (m, {flag.flags.shape[0]}) arrays, got "
                                        f"{[a.shape for a in arrays]}")
    out = FlagRecord(np.zeros((m, n), dtype=bool), np.empty((m, n)), np.empty((m, n)), np.empty((m, n)))
    flag.run(*arrays, *out)
    return out
