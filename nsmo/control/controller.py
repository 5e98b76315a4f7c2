r"""The sliding mode trajectory-tracking controller of the paper, eqs. (24)–(30), for n joints.

With the tracking error on the *estimated* state :math:`\varsigma = x_d - \hat x`
(eq. 23) the switching function is (eq. 24)

.. math::

    \hat s = G\varsigma - G\int_0^t (A + K)\varsigma\,d\tau,

and the torque is (eqs. 28–29)

.. math::

    u = M(\hat q)B^+\hat{\mathscr U}_\kappa + C(\hat q,\dot{\hat q})\dot{\hat q} + G(\hat q) + F(\dot{\hat q}),
    \qquad
    \hat{\mathscr U}_\kappa = -Ax_d + \dot x_d - \bar L_1(y - C\hat x) - K\varsigma + \hat{\mathscr U}_s,

with :math:`\hat{\mathscr U}_s = \sigma_{30}\,\rho\,\sigma(\hat s)` (eq. 30). Since
:math:`B^+ = [0\; I_n]` keeps only the last n rows, the torque is one RNEA call,
``u = rnea(q̂, q̂̇, a) + F(q̂̇)`` with :math:`a = B^+\hat{\mathscr U}_\kappa`.

Sign of eq. (30): the paper prints :math:`\hat{\mathscr U}_s = (-\|\cdot\| - \|\cdot\| - \vartheta)\operatorname{sgn}(\hat s)`,
but its proof (31)–(32) needs :math:`-\hat{\mathscr U}_s` to be :math:`-\rho\operatorname{sgn}(\hat s)`
for :math:`\dot V \le -\vartheta\,\hat s^T G\operatorname{sgn}(\hat s)`. nsmo uses the sign the
proof needs (:math:`\sigma_{30} = +1`, the term then pushes ŝ towards 0);
``ControllerGains.sign30 = -1`` reproduces the printed sign.

The integral in (24) is accumulated with the rectangle rule at the control period.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .._checks import as_vector, fast_vector, positive_scalar
from .._numba import all_finite
from ..design import ControllerGains, state_space
from ..errors import InputError
from ..estimation import Estimate
from ..switching import switching_code
from . import _kernels

__all__ = ["SlidingModeController"]


class SlidingModeController:
    """Sliding mode tracking controller on the observer's estimate (eqs. 24–30).

    Args:
        robot: The :class:`nsmo.Robot`.
        gains: :class:`nsmo.design.ControllerGains` (``ControllerGains.paper()`` or
            ``nsmo.design_controller(robot, observer_gains)``).
        dt: Control period, s.
    """

    def __init__(self, robot, gains: ControllerGains, dt: float):
        n = robot.n
        self.robot = robot
        self.gains = gains.validate(n)
        self.dt = positive_scalar(dt, "dt")
        self.n = n
        A, _, _ = state_space(n)
        # The law's matrices and vectors in one buffer (layout in nsmo.control._kernels): few kernel arguments.
        P0 = _kernels.C_P
        self._V = V = np.zeros((P0 + 6 * n, 2 * n))
        V[P0:P0 + 2 * n] = gains.G
        self._A = A
        self._K_rows = V[P0 + 2 * n:P0 + 5 * n]                      # (A + K) dt, then B⁺K
        self._K_rows[:] = self.feedback_rows(gains.K)
        V[P0 + 5 * n:, :n] = gains.L1[n:]                           # B⁺L̄₁
        V[3, :n] = gains.sign30 * np.asarray(gains.rho, dtype=float)
        V[4, :n], V[5, :n] = robot.viscous, robot.coulomb
        kind, inv_eps = switching_code(gains.switching, gains.boundary_layer)
        V[_kernels.C_SCALARS, 0] = inv_eps
        V[5, n:] = 1.0 / robot.coulomb_velocity
        V[_kernels.C_FLAGS, :2] = kind, float(bool(gains.compensate_disturbance))
        self._a, self._fric = V[6, :n], V[7, :n]
        self._s = V[1].view()
        self._s.flags.writeable = False
        self._model, self._data = robot.model, robot.model.createData()
        self._u = V[_kernels.C_U, :n]                                 # the torque of eq. (28), reused per period
        _kernels.warm_up()

    def feedback_rows(self, K: np.ndarray) -> np.ndarray:
        """The rows of the law's buffer a feedback gain K (2n × 2n, as ``place_controller`` gives it) makes: (A + K)·dt
        for eq. (24)'s integral, then B⁺K, the rows of eq. (29) that reach the torque; for :meth:`use_feedback`."""
        n = self.n
        return np.vstack([(self._A + K) * self.dt, K[n:]])

    def use_feedback(self, rows: np.ndarray) -> None:
        """From now on, the feedback gain whose :meth:`feedback_rows` these are (stop category 2's stiffer hold, and
        back: ``feedback_rows(gains.K)``); G, ρ, L̄₁ and the integral so far are kept."""
        self._K_rows[:] = rows

    def reset(self) -> None:
        """Zero the integral of eq. (24) (call when a new trajectory starts)."""
        self._V[0:2] = 0.0

    def unwind(self, joints) -> None:
        """Take back the last update's increment of the eq. (24) integral on the given joints (a boolean mask
        or indices): anti-windup by conditional integration, for a period whose torque saturated there."""
        n = self.n
        idx = np.arange(n)[np.asarray(joints)]
        V = self._V
        for rows in (idx, n + idx):
            V[0, rows] -= V[8, rows]

    def advance_saturate(self, qd, vd, ad, qh, vh, y, tau_d, limit: np.ndarray, out: np.ndarray) -> bool:
        """:meth:`advance` then :meth:`saturate` of its torque into ``out``, in one call (the period no bound of
        eqs. 35–36 acts); the unsaturated torque stays in :attr:`torque`. Returns whether any joint saturated."""
        _kernels.smc_step(qd, vd, ad, qh, vh, y, self._V)
        return _kernels.smc_finish_saturate(pin.rnea(self._model, self._data, qh, vh, self._a), self._V, tau_d, limit,
                                            out)

    @property
    def buffer(self) -> np.ndarray:
        """The array the law's kernels work on (layout in :mod:`nsmo.control._kernels`), for a loop that calls them
        itself (:class:`nsmo.ControlCycle`): ``smc_step``, RNEA at (q̂, q̂̇, :attr:`acceleration`), then
        ``smc_finish_saturate``. Written into, it changes the controller."""
        return self._V

    @property
    def acceleration(self) -> np.ndarray:
        """a = B⁺Û_κ of the last :meth:`advance` (eq. 29; a view): RNEA's acceleration argument for eq. (28)."""
        return self._a

    @property
    def torque(self) -> np.ndarray:
        """The torque of eq. (28) of the last :meth:`advance` (a view the next call overwrites)."""
        return self._u

    def saturate(self, u: np.ndarray, limit: np.ndarray, out: np.ndarray) -> bool:
        """``out`` = u clipped to ±limit (the effort limits); where a joint saturates, the last :meth:`advance`'s
        increment of the eq. (24) integral is taken back there (anti-windup by conditional integration, as
        :meth:`unwind`). Returns whether any joint saturated."""
        return _kernels.saturate_step(u, limit, self._V, out)

    def limit_rate(self, u: np.ndarray, limit: np.ndarray, prev: np.ndarray, rate_dt: np.ndarray, out: np.ndarray,
                   unwind: bool = True) -> bool:
        """``out`` (u saturated by :meth:`saturate`) clipped to ``prev`` ± ``rate_dt`` (the drives' torque-rate limits
        times the period); with ``unwind``, a joint the rate clipped (and the effort limit did not) has the last
        :meth:`advance`'s increment of the eq. (24) integral taken back. Returns whether any joint was clipped."""
        return _kernels.rate_step(u, limit, prev, rate_dt, self._V, unwind, out)

    @property
    def s(self) -> np.ndarray:
        """The switching function ŝ of eq. (24) at the last update (a read-only view)."""
        return self._s

    def update(self, t: float, x_d, xdot_d, estimate: Estimate, q_measured) -> np.ndarray:
        """Torque u of eq. (28) for the desired state x_d = [q_d; q̇_d] and its derivative [q̇_d; q̈_d].

        Args:
            t: Time, s (for the record; the law is time-invariant).
            x_d: Desired state (2n,).
            xdot_d: Its time derivative (2n,).
            estimate: The observer's :class:`Estimate` at this sample.
            q_measured: The measured joint positions y (n,).

        Raises:
            InputError: Wrong sizes or non-finite values (the integral is left as it was).
        """
        n = self.n
        if not all(hasattr(estimate, k) for k in ("q", "v", "tau_d")):
            raise InputError("estimate", f"expected the observer's Estimate (q, v, tau_d), got {estimate!r}")
        xd = fast_vector(x_d, 2 * n, "x_d")
        xdd = fast_vector(xdot_d, 2 * n, "xdot_d")
        y = fast_vector(q_measured, n, "q_measured")
        qh = fast_vector(estimate.q, n, "estimate.q")
        vh = fast_vector(estimate.v, n, "estimate.v")
        if not (all_finite(xd, xdd) and all_finite(y, qh) and all_finite(vh, vh)):
            for val, size, name in ((x_d, 2 * n, "x_d"), (xdot_d, 2 * n, "xdot_d"), (q_measured, n, "q_measured"),
                                    (estimate.q, n, "estimate.q"), (estimate.v, n, "estimate.v")):
                as_vector(val, size, name)                          # raises with the index
        return self.advance(xd[:n], xd[n:], xdd[n:], qh, vh, y, estimate.tau_d).copy()

    def advance(self, qd, vd, ad, qh, vh, y, tau_d) -> np.ndarray:
        """The law of :meth:`update`, unchecked: on float64 vectors of the robot's size, already checked finite (the
        1 kHz loop's entry). Returns a view the next call overwrites (:meth:`update` returns a copy)."""
        # ς = x_d − x̂ (eq. 23), ŝ (eq. 24), a = B⁺Û_κ (eqs. 29–30) and F(q̂̇), in one compiled step.
        _kernels.smc_step(qd, vd, ad, qh, vh, y, self._V)
        _kernels.smc_finish(pin.rnea(self._model, self._data, qh, vh, self._a), self._V, tau_d)
        return self._u                                                    # eq. (28), a view the next period overwrites
