r"""Thresholds sized from data: what the observer reads on contact-free motion, with a margin (``nsmo calibrate``).

Even an identified model leaves a residual that grows with speed and acceleration; hand-set
constants either flag fast motions or miss light touches. From contact-free logs, with the
observer run offline (:func:`nsmo.control.offline.estimate_log`):

* **static**: :math:`\tau_{s,i} = m \cdot Q_p(|\hat\tau_{d,i}|)`, a high quantile p (default
  0.999) of the reconstructed disturbance times a safety margin m (default 1.5);
* **dynamic** (Fig. 5 with a moving threshold, as :class:`~nsmo.control.protection.DisturbanceFlag`):
  :math:`\tau_{s,i}(t) = \tau_{0,i} + c_{v,i}|\dot{\hat q}_i| + c_{a,i}|\ddot q_i| + c_{u,i}|u_i|`, the
  smallest thresholds that cover every sample with the margin, by a linear program per joint
  (``scipy.optimize.linprog``), with :math:`x_k = [1, |\dot{\hat q}_k|, |\ddot q_k|, |u_k|]`:

  .. math::

      \min_{\theta \ge 0}\ \frac1K\sum_k \theta^T x_k
      \quad\text{s.t.}\quad \theta^T x_k \ge m\,|\hat\tau_{d,k}|\ \ \forall k,
      \qquad \tau_0 \ge m\,\tau_{rest},

  with :math:`\tau_{rest}` the median of :math:`|\hat\tau_d|` over the slowest tenth of the
  samples: a floor that keeps τ_0 above the observer's noise at rest in states the logs did not visit.

A contact in a "contact-free" log would inflate every threshold: a sample above 3 times the
joint's 99th percentile is refused as a clear outlier, with its time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, NsmoError
from .offline import motion_acceleration
from .protection import ProtectionParams

__all__ = ["Calibration", "CalibrationError", "MIN_DURATION", "calibrate", "false_alarm_seconds"]

#: Seconds of contact-free data calibration needs at least.
MIN_DURATION = 5.0
#: A sample above this many times the joint's 99th percentile of |τ̂_d| is a clear outlier (a contact).
OUTLIER_RATIO = 3.0


class CalibrationError(NsmoError, ValueError):
    """The calibration data cannot give trustworthy thresholds (too short, a contact in it)."""


@dataclass
class Calibration:
    """Static and dynamic thresholds fitted by :func:`calibrate`, and the figures behind them.

    Attributes:
        tau_s: The static thresholds (n,).
        tau_0, c_v, c_a, c_u: The dynamic thresholds' coefficients (n,).
        quantile, margin: p and m of the module docstring.
        typical_speed, typical_acceleration, typical_torque: Medians of |q̂̇|, |q̈| and |u| over the data.
        peak: max |τ̂_d| per joint over the data.
        duration: Seconds of data.
        notes: What was found.
    """

    tau_s: np.ndarray
    tau_0: np.ndarray
    c_v: np.ndarray
    c_a: np.ndarray
    c_u: np.ndarray
    quantile: float
    margin: float
    typical_speed: np.ndarray
    typical_acceleration: np.ndarray
    typical_torque: np.ndarray
    peak: np.ndarray
    duration: float
    notes: list = field(default_factory=list)

    def params(self, n: int, dynamic: bool = True, **kw) -> ProtectionParams:
        """:class:`ProtectionParams` with these thresholds (``kw``: the other settings)."""
        if dynamic:
            return ProtectionParams(n=n, tau_s=self.tau_0, c_v=self.c_v, c_a=self.c_a, c_u=self.c_u, **kw)
        return ProtectionParams(n=n, tau_s=self.tau_s, **kw)

    def detectable(self) -> dict:
        """The smallest disturbance torque each set detects, per joint: at rest and at the data's typical motion."""
        at_typ = (self.tau_0 + self.c_v * self.typical_speed + self.c_a * self.typical_acceleration
                  + self.c_u * self.typical_torque)
        return {"static": self.tau_s.tolist(), "dynamic_at_rest": self.tau_0.tolist(),
                "dynamic_at_typical_motion": at_typ.tolist()}


def _signals(estimates, skip: float):
    """|τ̂_d|, |q̂̇|, |q̈| and t of every sample, the first ``skip`` seconds of each piece left out."""
    keep = [(e.t - e.t[0]) >= skip for e in estimates]
    tau = np.concatenate([np.abs(e.tau_d_hat)[k] for e, k in zip(estimates, keep)])
    v = np.concatenate([np.abs(e.v_hat)[k] for e, k in zip(estimates, keep)])
    a = np.concatenate([np.abs(motion_acceleration(e.q, e.dt))[k] for e, k in zip(estimates, keep)])
    u = np.concatenate([np.abs(np.vstack([np.zeros((1, e.tau.shape[1])), e.tau[:-1]]))[k]   # the torque of the
                        for e, k in zip(estimates, keep)])                                   # last period
    t = np.concatenate([e.t[k] for e, k in zip(estimates, keep)])
    return tau, v, a, u, t


def calibrate(estimates, *, quantile: float = 0.999, margin: float = 1.5, max_samples: int = 20000,
              allow_outliers: bool = False, skip: float = 1.0) -> Calibration:
    """Fit static and dynamic thresholds to the observer's output on contact-free logs.

    Args:
        estimates: :class:`~nsmo.control.offline.LogEstimate` of each contact-free log (one robot).
        quantile: p of the static thresholds.
        margin: m ≥ 1.
        max_samples: The LP uses at most this many samples (evenly spread).
        allow_outliers: Fit even with a clear outlier (else :class:`CalibrationError`).
        skip: Seconds left out at the start of each log: the observer's start-up (it starts at rest
            with f̂_d = 0 wherever the arm is), as the metrics' warm-up.

    Raises:
        CalibrationError: Less than :data:`MIN_DURATION` s of data, or a clear outlier.
    """
    from scipy.optimize import linprog

    estimates = list(estimates) if isinstance(estimates, (list, tuple)) else [estimates]
    if not 0.5 <= quantile < 1 or not margin >= 1:
        raise InputError("calibrate", f"quantile {quantile!r} in [0.5, 1) and margin {margin!r} >= 1 expected")
    duration = sum(max(float(e.t.shape[0] * e.dt) - skip, 0.0) for e in estimates)
    if duration < MIN_DURATION:
        raise CalibrationError(f"calibration needs at least {MIN_DURATION:g} s of contact-free motion after the "
                               f"first {skip:g} s of each log; the logs have {duration:.3g} s")
    tau, v, a, u, t = _signals(estimates, skip)
    names = estimates[0].joint_names
    n = tau.shape[1]
    notes = []
    q99 = np.quantile(tau, 0.99, axis=0)
    for i in range(n):
        k = int(np.argmax(tau[:, i]))
        if tau[k, i] > OUTLIER_RATIO * max(q99[i], 1e-12):
            msg = (f"joint {names[i]} at t = {t[k]:.3f} s: |tau_d_hat| = {tau[k, i]:.4g}, {tau[k, i] / q99[i]:.3g} times "
                   f"its 99th percentile ({q99[i]:.4g}): a contact in a contact-free log?")
            if not allow_outliers:
                raise CalibrationError(msg + " Cut it out of the log, or pass --allow-outliers")
            notes.append("outlier kept: " + msg)
    tau_s = margin * np.quantile(tau, quantile, axis=0)
    step = max(1, tau.shape[0] // max_samples)
    T, V, A, U = tau[::step], v[::step], a[::step], u[::step]
    slow = v <= np.quantile(v, 0.1, axis=0)
    rest = np.array([np.median(tau[slow[:, i], i]) for i in range(n)])
    coef = np.empty((4, n))
    for i in range(n):
        # variables (τ0, c_v, c_a, c_u); cost: the mean threshold; −(τ0 + c_v|v| + c_a|a| + c_u|u|) ≤ −m |τ̂|
        X = np.column_stack([np.ones(len(T)), V[:, i], A[:, i], U[:, i]])
        res = linprog(c=X.mean(axis=0), A_ub=-X, b_ub=-margin * T[:, i],
                      bounds=[(margin * rest[i], None)] + [(0, None)] * 3, method="highs")
        if res.status != 0:
            raise CalibrationError(f"the threshold LP for joint {names[i]} failed: {res.message}")
        coef[:, i] = res.x
    tau_0, c_v, c_a, c_u = coef
    return Calibration(tau_s, tau_0, c_v, c_a, c_u, quantile, margin, np.median(v, axis=0), np.median(a, axis=0),
                       np.median(u, axis=0), tau.max(axis=0), duration, notes)


def false_alarm_seconds(robot, estimate, params: ProtectionParams, skip: float = 1.0) -> float:
    """Seconds flagged by ``params`` over a (contact-free) log's estimate, replayed through the flag, after
    the first ``skip`` seconds (the observer's start-up)."""
    flag = params.flag(estimate.dt)
    acc = motion_acceleration(estimate.q, estimate.dt) if flag.dynamic else np.zeros_like(estimate.q)
    flagged = 0
    zero = np.zeros(robot.n)
    for k in range(estimate.t.shape[0]):
        f = flag.update(estimate.tau_d_hat[k], estimate.v_hat[k], acc[k], estimate.tau[k - 1] if k else zero)
        flagged += bool(f.any()) and estimate.t[k] - estimate.t[0] >= skip
    return flagged * estimate.dt
