r"""The sliding mode observer of the paper, eqs. (12), (14), (15) and (18), for n joints.

.. math::

    \bar E\dot{\hat{\bar x}} = \bar A\hat{\bar x} + \bar B g(\hat x, u) + \bar L_f u_s
        + \bar L(y - \bar C\hat{\bar x}), \qquad \bar L_f = \bar B_f,

    u_s = -\rho\,\sigma(s), \quad s = H\bar C\bar e = H(\hat q - q), \qquad
    \hat\tau_d = M(q)\hat f_d,

with σ the switching function (``"sign"`` as in eq. 14, or a boundary layer) and
:math:`g(\hat x, u) = M^{-1}(\hat q)[u - C(\hat q,\dot{\hat q})\dot{\hat q} - G(\hat q) - F(\dot{\hat q})]`
evaluated by Pinocchio's ABA.

Discretization: the linear part :math:`A_e = \bar E^{-1}(\bar A - \bar L\bar C)` is
discretized exactly over each (sub-)step h, with the measurement y interpolated
linearly between the previous and the current sample (first-order hold) and
g and u_s held over the sub-step (zero-order hold):

.. math::

    \hat{\bar x}^+ = e^{A_e h}\hat{\bar x} + \Gamma_0\,\bar E^{-1}\bar L\,y_a + \Gamma_1\,\bar E^{-1}\bar L\,(y_b - y_a)
        + \Gamma_0\,\bar E^{-1}(\bar B g + \bar B_f u_s).

Exact discretization keeps the observer stable for any pole magnitude (the
paper's 1 ms samples with gains in the thousands make forward Euler marginal).

Guards against divergence on finite but absurd input: the velocity fed to g is
clipped to ``v_guard`` (default 10× the robot's velocity limit, 100 rad/s where it
has none), the torque to ``u_guard`` (10× the effort limit, 1e4 N m where none),
and g itself to ±1e6; with a Hurwitz A_e the estimate then stays bounded.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from . import _kernels
from ._checks import as_vector, fast_vector, positive_scalar
from .descriptor import descriptor_form
from .design import ObserverGains, check_observer
from .errors import InputError, NsmoError
from .switching import switching_code

__all__ = ["Estimate", "SlidingModeObserver", "discretize_foh"]

G_GUARD = 1e6


class Estimate(NamedTuple):
    """What an observer returns at each sample (an immutable record; a NamedTuple because it is
    made 1000 times a second).

    Attributes:
        q: Estimated joint positions q̂.
        v: Estimated joint velocities q̂̇.
        tau_d: Reconstructed disturbance torque τ̂_d = M(q) f̂_d (eq. 18).
        f_d: Estimated decoupled disturbance f̂_d = M⁻¹τ̂_d (eq. 6), rad/s².
        s: Switching variable s = H (q̂ − q) of eq. (15) (zeros for observers without one).
    """

    q: np.ndarray
    v: np.ndarray
    tau_d: np.ndarray
    f_d: np.ndarray
    s: np.ndarray


def discretize_foh(Ae: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Exact discretization of :math:`\dot x = A_e x + B w(t)` over h.

    Returns :math:`(\Phi, \Gamma_0, \Gamma_1)` with
    :math:`x(h) = \Phi x(0) + \Gamma_0 w(0) + \Gamma_1 (w(h) - w(0))` for w linear on
    [0, h] (first-order hold); for w held constant the last term is absent.
    """
    nx, m = B.shape
    F = np.zeros((nx + 2 * m, nx + 2 * m))
    F[:nx, :nx] = Ae * h
    F[:nx, nx:nx + m] = B * h
    F[nx:nx + m, nx + m:] = np.eye(m)
    E = sla.expm(F)
    return E[:nx, :nx], E[:nx, nx:nx + m], E[:nx, nx + m:]


class SlidingModeObserver:
    """Sliding mode observer of joint velocities and disturbance torques from joint positions.

    Args:
        robot: The :class:`nsmo.Robot` whose model gives g(x̂, u) and M(q).
        gains: :class:`nsmo.design.ObserverGains` (e.g. ``ObserverGains.paper()`` or
            ``nsmo.design_observer(robot, dt)``).
        dt: Sample period, s.
        v_guard, u_guard: Divergence guards (see the module docstring).
        allow_unstable: Accept a Φ that is not positive definite and a non-Hurwitz error
            matrix (to reproduce the paper's printed Φ = −36 I, which diverges).

    Raises:
        DesignError: Φ not positive definite or the error matrix not Hurwitz.

    Call :meth:`update` once per sample with the measured q of this sample and the
    torque that acted during the sample that just ended. The first call (or
    :meth:`reset`) starts the estimate at x̂ = [q; 0; 0].
    """

    def __init__(self, robot, gains: ObserverGains, dt: float, *, v_guard=None, u_guard=None,
                 allow_unstable: bool = False):
        n = robot.n
        self.robot = robot
        self.gains = gains.validate(n)
        self.dt = positive_scalar(dt, "dt")
        self.n = n
        desc = descriptor_form(n, gains.Phi, require_positive=not allow_unstable)
        self.descriptor = desc
        Ae = desc.error_matrix(gains.L)
        self.poles = np.linalg.eigvals(Ae)
        if not allow_unstable:
            check_observer(desc, gains.L)
        h = self.dt / gains.substeps
        Einv = desc.E_inv
        Bl = Einv @ gains.L                        # measurement injection
        Bw = Einv @ np.hstack([desc.B_bar, desc.Bf_bar])  # [g, u_s] injection (Ē⁻¹B̄ = B̄)
        Ad, G0y, G1y = discretize_foh(Ae, Bl, h)
        _, G0w, _ = discretize_foh(Ae, Bw, h)
        # One matrix for the whole step: x⁺ = W [x; y_a; Δy; g; u_s] (see the module docstring).
        self._W = np.ascontiguousarray(np.hstack([Ad, G0y, G1y, G0w]))
        self._sub = gains.substeps
        self._kind, self._inv_eps = switching_code(gains.switching, gains.boundary_layer)
        self._H = np.ascontiguousarray(gains.H, dtype=float)
        self._rho = np.asarray(gains.rho, dtype=float).copy()
        vg = np.where(np.isfinite(robot.v_max), 10 * robot.v_max, 100.0) if v_guard is None else v_guard
        ug = np.where(np.isfinite(robot.tau_max), 10 * robot.tau_max, 1e4) if u_guard is None else u_guard
        self._v_guard = np.broadcast_to(np.asarray(vg, dtype=float), (n,)).copy()
        self._u_guard = np.broadcast_to(np.asarray(ug, dtype=float), (n,)).copy()
        self._viscous, self._coulomb = robot.viscous.copy(), robot.coulomb.copy()
        self._inv_cv = 1.0 / robot.coulomb_velocity
        self._model, self._data = robot.model, robot.model.createData()
        # Work buffers, reused every step (no allocation in the loop).
        self._w = np.zeros(7 * n)
        self._vh, self._tau, self._s = np.zeros(n), np.zeros(n), np.zeros(n)
        self._x = None
        self._x_next = np.zeros(3 * n)
        self._y = None
        _kernels.warm_up()

    # ------------------------------------------------------------------ state
    @property
    def initialized(self) -> bool:
        return self._x is not None

    def reset(self, q0) -> Estimate:
        """Restart the estimate at x̂ = [q0; 0; 0] (f̂_d = 0)."""
        q0 = as_vector(q0, self.n, "q0")
        self._x = np.concatenate([q0, np.zeros(2 * self.n)])
        self._x_next = np.zeros(3 * self.n)
        self._y = q0
        return self._estimate(q0, np.zeros(self.n))

    @property
    def state(self) -> np.ndarray:
        """The augmented estimate [q̂; q̂̇; f̂_d] (a copy)."""
        if self._x is None:
            raise InputError("observer", "not started: call reset(q0) or update(q, u_prev) first")
        return self._x.copy()

    # ------------------------------------------------------------------ one sample
    def update(self, q, u_prev) -> Estimate:
        """Advance one sample with the measured joint positions q and the torque of the last sample.

        Raises:
            InputError: q or u_prev of the wrong size or not finite (the state is left as it was).
        """
        n = self.n
        y = fast_vector(q, n, "q")
        u = fast_vector(u_prev, n, "u_prev")
        if not _kernels.all_finite(y, u):
            as_vector(q, n, "q"), as_vector(u_prev, n, "u_prev")   # raises with the index
        y = y.copy()                                               # kept as the next step's y0
        if self._x is None:
            return self.reset(y)
        x, xn, y0 = self._x, self._x_next, self._y
        vh, tau, model, data = self._vh, self._tau, self._model, self._data
        for k in range(self._sub):
            _kernels.smo_prepare(x, u, n, self._v_guard, self._u_guard, self._viscous, self._coulomb,
                                 self._inv_cv, vh, tau)
            g = pin.aba(model, data, x[:n], vh, tau)              # g(x̂, u) of eq. (12)
            _kernels.smo_update(x, y0, y, k, self._sub, g, self._W, self._H, self._rho, self._kind,
                                self._inv_eps, G_GUARD, n, self._w, self._s, xn)
            x, xn = xn, x
        if not _kernels.all_finite(x, self._s):  # only reachable with allow_unstable=True
            raise NsmoError("observer diverged (non-finite estimate; only possible with allow_unstable=True); "
                            "state left at the last finite value")
        self._x, self._x_next, self._y = x, xn, y
        return self._estimate(y, self._s.copy())

    def _estimate(self, y: np.ndarray, s: np.ndarray) -> Estimate:
        n = self.n
        M = pin.crba(self._model, self._data, y)                   # upper triangle of M(q)
        q, v, f, tau = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        _kernels.smo_output(self._x, M, n, q, v, f, tau)            # eq. (18): τ̂_d = M(q) f̂_d
        return Estimate(q=q, v=v, tau_d=tau, f_d=f, s=s)
