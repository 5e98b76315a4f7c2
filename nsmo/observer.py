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

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from ._checks import as_vector, positive_scalar
from .descriptor import descriptor_form
from .design import ObserverGains, check_observer
from .errors import InputError, NsmoError
from .switching import switching_function

__all__ = ["Estimate", "SlidingModeObserver", "discretize_foh"]

G_GUARD = 1e6


@dataclass(frozen=True)
class Estimate:
    """What an observer returns at each sample.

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
        self._Ad = Ad
        self._G0y, self._G1y = G0y, G1y
        self._Gg, self._Gs = G0w[:, :n], G0w[:, n:]
        self._sub = gains.substeps
        self._sigma = switching_function(gains.switching, gains.boundary_layer)
        self._H = gains.H
        self._rho = np.asarray(gains.rho, dtype=float)
        self._v_guard = np.where(np.isfinite(robot.v_max), 10 * robot.v_max, 100.0) if v_guard is None else v_guard
        self._u_guard = np.where(np.isfinite(robot.tau_max), 10 * robot.tau_max, 1e4) if u_guard is None else u_guard
        self._model, self._data = robot.model, robot.model.createData()
        self._x = None
        self._y = None

    # ------------------------------------------------------------------ state
    @property
    def initialized(self) -> bool:
        return self._x is not None

    def reset(self, q0) -> Estimate:
        """Restart the estimate at x̂ = [q0; 0; 0] (f̂_d = 0)."""
        q0 = as_vector(q0, self.n, "q0")
        self._x = np.concatenate([q0, np.zeros(2 * self.n)])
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
        y = as_vector(q, self.n, "q")
        u = as_vector(u_prev, self.n, "u_prev")
        if self._x is None:
            return self.reset(y)
        n, x = self.n, self._x
        y0 = self._y
        u = np.minimum(np.maximum(u, -self._u_guard), self._u_guard)
        dy = (y - y0) / self._sub
        s = np.zeros(n)
        for k in range(self._sub):
            ya = y0 + k * dy
            qh = x[:n]
            vh = np.minimum(np.maximum(x[n:2 * n], -self._v_guard), self._v_guard)
            g = pin.aba(self._model, self._data, qh, vh, u - self.robot._friction(vh))
            g = np.minimum(np.maximum(g, -G_GUARD), G_GUARD)
            s = self._H @ (qh - ya)                                 # eq. (15): s = H C̄ ē
            us = -self._rho * self._sigma(s)                        # eq. (14)
            x = self._Ad @ x + self._G0y @ ya + self._G1y @ dy + self._Gg @ g + self._Gs @ us
        if not np.isfinite(x).all():  # only reachable with allow_unstable=True
            raise NsmoError("observer diverged (non-finite estimate; only possible with allow_unstable=True); "
                            "state left at the last finite value")
        self._x, self._y = x, y
        return self._estimate(y, s)

    def _estimate(self, y: np.ndarray, s: np.ndarray) -> Estimate:
        n, x = self.n, self._x
        f = x[2 * n:].copy()
        M = self.robot._mass_matrix(y, self._data)
        return Estimate(q=x[:n].copy(), v=x[n:2 * n].copy(), tau_d=M @ f, f_d=f, s=s)  # eq. (18): τ̂_d = M(q) f̂_d
