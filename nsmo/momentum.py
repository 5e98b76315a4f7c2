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

from ._checks import as_vector, positive_scalar
from .errors import InputError
from .observer import Estimate

__all__ = ["MomentumObserver"]


class MomentumObserver:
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
        self.robot, self.n = robot, n
        self.dt = positive_scalar(dt, "dt")
        K = np.asarray(gain, dtype=float)
        K = np.full(n, float(K)) if K.ndim == 0 else K
        if K.shape != (n,) or not np.isfinite(K).all() or np.any(K <= 0):
            raise InputError("gain", f"expected a positive gain or {n} of them (1/s), got {gain!r}")
        self.gain = K
        Tf = 1.0 / (4.0 * K.max()) if filter_time_constant is None else positive_scalar(
            filter_time_constant, "filter_time_constant")
        self.filter_time_constant = Tf
        self._alpha = 1.0 - np.exp(-self.dt / Tf)
        self._model, self._data = robot.model, robot.model.createData()
        self.name = f"momentum(K={K.max():g})"
        self._q = None

    @property
    def initialized(self) -> bool:
        return self._q is not None

    def reset(self, q0) -> Estimate:
        """Restart at rest at q0 (r = 0)."""
        q0 = as_vector(q0, self.n, "q0")
        self._q, self._v = q0, np.zeros(self.n)
        self._r = np.zeros(self.n)
        self._p0 = np.zeros(self.n)
        self._integral = np.zeros(self.n)
        return Estimate(q=q0.copy(), v=self._v.copy(), tau_d=self._r.copy(), f_d=np.zeros(self.n), s=np.zeros(self.n))

    def update(self, q, u_prev, v=None) -> Estimate:
        """One sample: measured q, the torque of the last sample, and optionally the exact velocity.

        Args:
            q: Measured joint positions.
            u_prev: The torque that acted during the sample that just ended.
            v: The joint velocity, if measured (then the finite difference and filter are skipped).
        """
        y = as_vector(q, self.n, "q")
        u = as_vector(u_prev, self.n, "u_prev")
        vm = None if v is None else as_vector(v, self.n, "v")
        if self._q is None:
            est = self.reset(y)
            if vm is not None:
                self._v = vm
                self._p0 = self.robot._mass_matrix(y, self._data) @ vm
            return est
        if vm is None:
            raw = (y - self._q) / self.dt
            vm = self._v + self._alpha * (raw - self._v)
        m, d = self._model, self._data
        C = pin.computeCoriolisMatrix(m, d, y, vm)
        G = pin.computeGeneralizedGravity(m, d, y)
        beta = G + self.robot._friction(vm) - C.T @ vm
        self._integral = self._integral + (u - beta + self._r) * self.dt
        M = self.robot._mass_matrix(y, d)
        self._r = self.gain * (M @ vm - self._p0 - self._integral)
        self._q, self._v = y, vm
        return Estimate(q=y, v=vm.copy(), tau_d=self._r.copy(), f_d=np.linalg.solve(M, self._r), s=np.zeros(self.n))
