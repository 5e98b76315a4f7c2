r"""The generalized momentum observer: the baseline the paper's sliding mode observer is compared with.

De Luca and Mattone's residual (see Haddadin, De Luca, Albu-Schäffer, "Robot Collisions: A
Survey on Detection, Isolation, and Identification", IEEE T-RO 2017, Sec. IV):

.. math::

    r(t) = K_O\Big[p(t) - p(0) - \int_0^t \big(u + C^T(q,\dot q)\dot q - G(q) - F(\dot q) + r\big)\,ds\Big],
    \qquad p = M(q)\dot q,

so that :math:`\dot r = K_O(\tau_d - r)`: a first-order estimate of the disturbance torque
with time constant 1/K_O per joint, needing no acceleration and no inverse of M.

It needs the joint velocity. From encoders alone that is a finite difference of the
positions, low-pass filtered (part of the baseline, tuned fairly in the benchmarks):

.. math::

    \dot q_{raw,k} = (q_k - q_{k-1})/\Delta t, \qquad
    \dot q_k = \dot q_{k-1} + \alpha(\dot q_{raw,k} - \dot q_{k-1}), \quad \alpha = 1 - e^{-\Delta t/T_f},

the exact discretization of :math:`T_f\ddot q_f + \dot q_f = \dot q_{raw}` with the raw
derivative held over the sample: a step in velocity reaches 63 % after T_f.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._checks import as_vector, fast_vector, per_joint, positive_scalar
from .._numba import all_finite
from ..errors import InputError
from . import _kernels
from .observer import Estimate

__all__ = ["MomentumBase", "MomentumObserver"]


class MomentumBase:
    """What the observers on the generalized momentum share (this one and
    :class:`~nsmo.estimation.kalman.DisturbanceKalmanFilter`): every vector of a sample in one (9, n) buffer ``_V``
    (rows 0 the last reading, 1 the velocity, 2 τ̂_d, 6 the model's viscous and 7 its Coulomb friction, 8 f̂_d =
    M⁻¹τ̂_d; the others each observer's own, as ``_kernels`` documents), a work matrix for M's Cholesky factor, the
    estimate, and the model terms of the momentum's rate, C(q, q̇), G(q) and M(q), at the buffer's state."""

    def _setup(self, robot, dt: float) -> None:
        self.robot, self.n = robot, robot.n
        self.dt = positive_scalar(dt, "dt")
        self._V = np.zeros((9, robot.n))
        self._V[6], self._V[7] = robot.viscous, robot.coulomb
        self._L = np.zeros((robot.n, robot.n))
        self._model, self._data = robot.model, robot.model.createData()
        self._started = False
        _kernels.warm_up()

    @property
    def initialized(self) -> bool:
        return self._started

    @property
    def estimate(self) -> Estimate:
        """The current estimate (a copy), as :attr:`nsmo.SlidingModeObserver.estimate`."""
        V = self._V
        return Estimate(q=V[0].copy(), v=V[1].copy(), tau_d=V[2].copy(), f_d=V[8].copy(), s=np.zeros(self.n))

    def clear(self) -> None:
        """Forget the estimate: the next ``update`` starts again at its reading."""
        self._started = False

    def _restart(self, q0, rows) -> Estimate:
        """Start again at rest at q0, the buffer's ``rows`` zeroed."""
        q0 = as_vector(q0, self.n, "q0")
        self._V[rows] = 0.0
        self._V[0] = q0
        self._started = True
        return self.estimate

    def _rate_terms(self):
        """C(q, q̇), G(q) and M(q) (upper triangle) at the buffer's reading and velocity: three Pinocchio calls."""
        m, d, q, v = self._model, self._data, self._V[0], self._V[1]
        return pin.computeCoriolisMatrix(m, d, q, v), pin.computeGeneralizedGravity(m, d, q), pin.crba(m, d, q)


class MomentumObserver(MomentumBase):
    """Generalized momentum observer with the same interface as :class:`nsmo.SlidingModeObserver`.

    Args:
        robot: The :class:`nsmo.Robot`.
        gain: K_O, 1/s (a number, or one per joint).
        dt: Sample period, s.
        filter_time_constant: T_f of the velocity filter, s (default 1/(4 K_O): the filter is
            four times faster than the residual, so it adds little lag to it).
    """

    def __init__(self, robot, gain, dt: float, *, filter_time_constant: float | None = None):
        n = robot.n
        self._setup(robot, dt)
        K = per_joint(gain, n)
        if K is None or not np.isfinite(K).all() or np.any(K <= 0):
            raise InputError("gain", f"expected a positive gain or {n} of them (1/s), got {gain!r}")
        self.gain = K
        Tf = 1.0 / (4.0 * K.max()) if filter_time_constant is None else positive_scalar(
            filter_time_constant, "filter_time_constant")
        self.filter_time_constant = Tf
        self._V[5] = K                   # rows of the buffer as documented in nsmo.estimation._kernels
        self._C = np.concatenate([[self.dt, 1.0 - np.exp(-self.dt / Tf)], 1.0 / robot.coulomb_velocity])
        self.name = f"momentum(K={K.max():g})"

    def reset(self, q0) -> Estimate:
        """Restart at rest at q0 (r = 0)."""
        return self._restart(q0, [1, 2, 3, 4, 8])

    def update(self, q, u_prev, v=None) -> Estimate:
        """One sample: measured q, the torque of the last sample, and optionally the exact velocity.

        Args:
            q: Measured joint positions.
            u_prev: The torque that acted during the sample that just ended.
            v: The joint velocity, if measured (then the finite difference and filter are skipped).

        Raises:
            InputError: A vector of the wrong size or not finite (the state is left as it was).
        """
        n, V = self.n, self._V
        y = fast_vector(q, n, "q")
        u = fast_vector(u_prev, n, "u_prev")
        vm = None if v is None else as_vector(v, n, "v")
        if not self._started:
            est = self.reset(y)
            if vm is not None:
                V[1] = vm
                V[3] = self.robot.mass_matrix(V[0], self._data) @ vm       # p(0)
            return est
        self.advance(y, u, vm)
        return self.estimate

    def advance(self, y: np.ndarray, u: np.ndarray, vm: np.ndarray | None = None) -> None:
        """One sample, as :meth:`update` but unchecked and without a copy (float64 vectors of the robot's size;
        a non-finite entry still raises InputError); the observer must be started. The estimate is in the
        observer's buffers (:meth:`update` returns it as a copy)."""
        n, V = self.n, self._V
        if vm is None:
            if not _kernels.momentum_velocity(V, y, u, self._C):
                as_vector(y, n, "q"), as_vector(u, n, "u_prev")            # raises with the index
        else:
            if not all_finite(y, u):
                as_vector(y, n, "q"), as_vector(u, n, "u_prev")
            V[0], V[1] = y, vm
        Cm, G, M = self._rate_terms()
        _kernels.momentum_residual(V, u, Cm, G, M, self._L, self._C)
