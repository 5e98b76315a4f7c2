r"""A disturbance Kalman filter on the generalized momentum: the third observer of the comparisons.

After Wahrburg et al., "Motor-current-based estimation of Cartesian contact forces and torques for robotic
manipulators and its application to force control", IEEE T-ASE 2018: the generalized momentum p = M(q)q̇ obeys

.. math::

    \dot p = u + C^T(q,\dot q)\dot q - G(q) - F(\dot q) + \tau_d,

with the disturbance a random walk, :math:`\dot\tau_d = w`. Per joint the state (p_i, τ_d,i) then moves by a
linear, time-invariant law with a known input, and the measurement :math:`z = M(q)\dot q` is linear in it, so the
filter's gain is the steady-state one (a 2 x 2 discrete Riccati equation per joint, solved once):

.. math::

    p^- = \hat p + \Delta t\,(u - G - F + C^T\dot q + \hat\tau_d), \quad e = M(q)\dot q - p^-,\quad
    \hat p = p^- + K_p e, \quad \hat\tau_d \leftarrow \hat\tau_d + K_\tau e,

with :math:`\dot q = (q_k - q_{k-1})/\Delta t` from the encoders. Noise: the measurement's from the encoder
resolution Δ (quantization ±Δ/2 on each reading, so :math:`\sigma_{\dot q} = \Delta/(\sqrt6\,\Delta t)` and
:math:`R_i = (M_{ii}(q_0)\,\sigma_{\dot q})^2`); the random walk's intensity :math:`Q_i` from a disturbance
bandwidth: the one that gives the estimate of a step disturbance the mean delay
:math:`\sum_k (1 - \hat\tau_k/\tau) \Delta t = 3/\omega` that a triple pole at −ω has (the sliding mode
observer's design, :func:`nsmo.design.design_observer`, places its poles there). Only the ratio Q/R sets the gain,
so the rule fixes the filter; R gives it its scale.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .._checks import as_vector, fast_vector, positive_scalar
from ..errors import DesignError
from . import _kernels
from .momentum import MomentumBase
from .observer import Estimate

__all__ = ["DisturbanceKalmanFilter", "kalman_gain", "mean_delay"]


def _gain(ratio: float, dt: float) -> np.ndarray:
    """The steady-state gain (K_p, K_τ) of the filter with Q/R = ratio (R = 1)."""
    A = np.array([[1.0, dt], [0.0, 1.0]])
    H = np.array([[1.0, 0.0]])
    P = sla.solve_discrete_are(A.T, H.T, np.diag([0.0, ratio]), np.array([[1.0]]))
    return (P @ H.T / (H @ P @ H.T + 1.0)).ravel()


def mean_delay(gain: np.ndarray, dt: float) -> float:
    r"""The mean delay of the filter's τ̂_d after a step of τ_d, s: :math:`\Delta t\,\sum_{k \ge 0}(1 - \hat\tau_k)`
    for a unit step, in closed form: the error obeys :math:`e_k = (I - K H) A\, e_{k-1}` from :math:`e_0 = (0, 1)`,
    so the sum is :math:`(0, 1)(I - (I - KH)A)^{-1}(0, 1)^T`."""
    A = np.array([[1.0, dt], [0.0, 1.0]])
    F = (np.eye(2) - np.outer(gain, [1.0, 0.0])) @ A
    return float(dt * np.linalg.solve(np.eye(2) - F, [0.0, 1.0])[1])


def kalman_gain(dt: float, delay: float) -> tuple[np.ndarray, float]:
    """The steady-state gain (K_p, K_τ) whose estimate has mean ``delay`` (s), and its Q/R (bisection on log Q/R).

    Raises:
        DesignError: A delay below what one period allows (the filter cannot be faster than about 2 samples).
    """
    lo, hi = -12.0, 24.0
    if mean_delay(_gain(10.0**hi, dt), dt) > delay:
        raise DesignError(f"a disturbance Kalman filter with a mean delay of {delay:.3g} s at a period of {dt:.3g} s: "
                          f"the fastest is {mean_delay(_gain(10.0**hi, dt), dt):.3g} s (lower the bandwidth)")
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if mean_delay(_gain(10.0**mid, dt), dt) > delay:
            lo = mid
        else:
            hi = mid
    return _gain(10.0**hi, dt), 10.0**hi


class DisturbanceKalmanFilter(MomentumBase):
    """Disturbance Kalman filter on the momentum (module docstring), with the interface of
    :class:`nsmo.SlidingModeObserver` (``reset``, ``update``, ``advance``, ``estimate``, ``clear``).

    Args:
        robot: The :class:`nsmo.Robot`.
        dt: Sample period, s.
        bandwidth: ω, rad/s: the mean delay of its estimate is 3/ω (as a triple pole at −ω).
        encoder_resolution: Δ, rad (default 2π/2^16); sets R, and with it Q.
        q0: The pose at which M_ii is read for R (default q = 0).
    """

    def __init__(self, robot, dt: float, bandwidth: float, *, encoder_resolution: float = 2 * np.pi / 2**16,
                 q0=None):
        n = robot.n
        self._setup(robot, dt)
        self.bandwidth = positive_scalar(bandwidth, "bandwidth")
        res = positive_scalar(encoder_resolution, "encoder_resolution")
        gain, ratio = kalman_gain(self.dt, 3.0 / self.bandwidth)
        q_ref = np.zeros(robot.model.nq) if q0 is None else as_vector(q0, n, "q0")
        Mii = np.diag(robot.mass_matrix(q_ref, robot.model.createData()))
        #: Measurement noise R and random-walk intensity Q per joint ((N m s)² and (N m)² per sample).
        self.R = (Mii * res / (np.sqrt(6.0) * self.dt)) ** 2
        self.Q = ratio * self.R
        self.gain = gain
        self._V[4], self._V[5] = gain[0], gain[1]
        self._C = np.concatenate([[self.dt], 1.0 / robot.coulomb_velocity])
        self.name = f"kalman(omega={self.bandwidth:g})"

    def reset(self, q0) -> Estimate:
        """Restart at rest at q0 (p̂ = 0, τ̂_d = 0)."""
        return self._restart(q0, [1, 2, 3, 8])

    def update(self, q, u_prev) -> Estimate:
        """One sample: the measured q and the torque that acted over the period that just ended (checked; the state
        is left as it was on bad input)."""
        y = fast_vector(q, self.n, "q")
        u = fast_vector(u_prev, self.n, "u_prev")
        if not self._started:
            return self.reset(y)
        self.advance(y, u)
        return self.estimate

    def advance(self, y: np.ndarray, u: np.ndarray) -> None:
        """One sample, as :meth:`update` but unchecked and without a copy (float64 vectors of the robot's size;
        a non-finite entry still raises InputError); the observer must be started."""
        V = self._V
        if not _kernels.kalman_velocity(V, y, u, self._C):
            as_vector(y, self.n, "q"), as_vector(u, self.n, "u_prev")          # raises with the index
        Cm, G, M = self._rate_terms()
        _kernels.kalman_update(V, u, Cm, G, M, self._L, self._C)

