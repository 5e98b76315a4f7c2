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

Innovation gating (not in the paper): a reading y whose innovation against the prediction,
:math:`|y_i - (\hat q_i + \Delta t\,\dot{\hat q}_i)|`, exceeds what the arm can move in one period,
``gate`` (default :math:`2 v_{max,i}\Delta t + 0.005`, v_max the URDF's velocity limit or 10 rad/s),
is a sensor glitch, not a motion: the observer replaces it by the prediction (it "predicts
through" the sample), counts it, and after ``fault_after`` rejections in a row on a joint
reports a sensor fault there (:attr:`SlidingModeObserver.sensor_fault`). A glitch therefore never
reaches τ̂_d, the flags or the torque. When the rejected readings agree with each other for ``relock_after``
samples in a row (default 50 ms; each within the gate of the one before), the sensor is steady and the estimate
is what went wrong (it was thrown by absurd input, or the arm was moved while the loop was paused): the
observer re-locks, restarting at x̂ = [y; 0; 0] with y the accepted readings (its joints are coupled through
M(q̂) and C(q̂, q̂̇), so a thrown joint spoils the others), counted per joint that re-locked in
:attr:`SlidingModeObserver.relocked`. Without it an estimate once thrown would predict through every later
reading, forever.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from .._checks import as_vector, fast_vector, per_joint, positive_scalar
from .._numba import entry_point
from ..design import ObserverGains, check_observer, descriptor_form
from ..errors import InputError, NsmoError
from ..switching import switching_code
from . import _kernels

__all__ = ["Estimate", "SlidingModeObserver", "discretize_foh"]

G_GUARD = 1e6
_ND, _F64 = np.ndarray, np.dtype(np.float64)


class Estimate(NamedTuple):
    """What an observer returns at each sample (an immutable record; a NamedTuple because it is
    made 1000 times a second).

    Attributes:
        q: Estimated joint positions q̂.
        v: Estimated joint velocities q̂̇.
        tau_d: Reconstructed disturbance torque τ̂_d = M(q) f̂_d (eq. 18).
        f_d: Estimated decoupled disturbance f̂_d = M⁻¹τ̂_d (eq. 6), rad/s².
        s: Switching variable s = H (q̂ − q) of eq. (15), the new q̂ against this sample's q (zeros for
            observers without one).
    """

    q: np.ndarray
    v: np.ndarray
    tau_d: np.ndarray
    f_d: np.ndarray
    s: np.ndarray


_new_estimate = tuple.__new__     # a NamedTuple made from a tuple without its keyword-argument wrapper (1000 a second)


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


def _guard(value, n: int, name: str) -> np.ndarray:
    """A divergence guard: one positive number (or ∞: no guard) per joint."""
    g = per_joint(value, n)
    if g is None or np.isnan(g).any() or np.any(g <= 0):
        raise InputError(name, f"expected a positive guard (a number, inf for none, or {n} of them), got {value!r}")
    return g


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
        gate: Innovation gate per joint (rad or m; a number or n), ``None`` for the default of the
            module docstring, ``False`` for none.
        fault_after: Consecutive rejected readings on a joint that make a sensor fault.
        relock_after: Consecutive rejected readings, each consistent with the one before, after which the joint
            re-locks onto the reading, s (default 0.05; at least ``fault_after`` + 1 samples).

    Raises:
        DesignError: Φ not positive definite or the error matrix not Hurwitz.

    Call :meth:`update` once per sample with the measured q of this sample and the
    torque that acted during the sample that just ended. The first call (or
    :meth:`reset`) starts the estimate at x̂ = [q; 0; 0].

    Attributes:
        initialized: Whether the estimate has started (by :meth:`reset` or a first :meth:`update`; :meth:`clear`
            ends it). Read it; the observer sets it.
        rejected, relocked: Per joint since the start, the readings the innovation gate rejected and the re-locks
            (views the gating kernel counts in).
        any_rejected: Whether the last sample rejected a reading.
    """

    def __init__(self, robot, gains: ObserverGains, dt: float, *, v_guard=None, u_guard=None,
                 allow_unstable: bool = False, gate=None, fault_after: int = 5, relock_after: float = 0.05):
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
        W = np.hstack([Ad, G0y, G1y, G0w])
        self._sub = gains.substeps
        self._kind, inv_eps = switching_code(gains.switching, gains.boundary_layer)
        vg = np.where(np.isfinite(robot.v_max), 10 * robot.v_max, 100.0) if v_guard is None else _guard(v_guard, n, "v_guard")
        ug = np.where(np.isfinite(robot.tau_max), 10 * robot.tau_max, 1e4) if u_guard is None else _guard(u_guard, n, "u_guard")
        vlim = np.where(np.isfinite(robot.v_max), robot.v_max, 10.0)
        if gate is False:
            G = np.full(n, np.inf)
        else:
            G = 2.0 * vlim * self.dt + 0.005 if gate is None else per_joint(gate, n)
            if G is None or not np.all(G > 0):
                raise InputError("gate", f"expected a positive innovation gate or {n} of them (rad or m), got {gate!r}")
        if isinstance(fault_after, bool) or not isinstance(fault_after, (int, np.integer)) or fault_after < 1:
            raise InputError("fault_after", f"expected a number of samples >= 1, got {fault_after!r}")
        self.fault_after = int(fault_after)
        relock = positive_scalar(relock_after, "relock_after")
        relock_steps = float(max(int(round(relock / self.dt)), self.fault_after + 1))
        # The whole state in three arrays (layouts in nsmo.estimation._kernels): the kernels take few arguments and
        # the loop allocates nothing.
        K = _kernels
        self._V = V = np.zeros((K.V_H + n, n))
        V[0], V[1] = np.broadcast_to(vg, (n,)), np.broadcast_to(ug, (n,))
        V[2], V[3], V[4] = robot.viscous, robot.coulomb, gains.rho
        V[K.V_GATE] = G
        V[K.V_H:] = gains.H
        self._X = X = np.zeros((K.X_W + 3 * n, 7 * n))
        X[K.X_SCALARS, 1:7] = inv_eps, G_GUARD, self.dt, relock_steps, self._kind, self._sub
        X[K.X_INV_CV, :n] = 1.0 / robot.coulomb_velocity
        X[K.X_W:] = W
        self._I = np.zeros((3, n), dtype=np.int64)  # consecutive rejected readings; since the start: rejected, re-locks
        self._run = self._I[0]
        self.rejected, self.relocked = self._I[1], self._I[2]    # views, counted by the gating kernel
        self.any_rejected = False                        # whether the last sample rejected a reading (cheap test)
        self._model, self._data = robot.model, robot.model.createData()
        self._qhat, self._vh, self._tau, self._yv = X[0, :n], V[5], V[6], V[9]
        # The estimate as read-only views of the buffer (what the control cycle reads; copied by update).
        views = [V[i].view() for i in (10, 11, 13, 12, 7)]
        for w in views:
            w.flags.writeable = False
        self._estimate_view = Estimate(*views)
        self.initialized = False
        self._shape = (n,)
        _kernels.warm_up()
        # The sub-step's kernel on the observer's buffers and Pinocchio's results, called without numba's dispatcher
        # (nsmo._numba.entry_point); the gate too where update() has checked its inputs (compiled for any strides).
        q0 = pin.neutral(robot.model)
        M0, g0 = pin.crba(self._model, self._data, q0), pin.aba(self._model, self._data, q0, np.zeros(n), np.zeros(n))
        self._update = entry_point(_kernels.smo_update, V, X, g0, M0, 0)
        strided = np.zeros(2 * n)[::2]
        self._gate_any = entry_point(_kernels.gate_begin, strided, strided, V, X, self._I)

    @property
    def gate(self) -> np.ndarray:
        """The innovation gate per joint, rad or m (∞: none); see the module docstring."""
        return self._V[_kernels.V_GATE].copy()

    @property
    def v_guard(self) -> np.ndarray:
        """The velocity guard per joint: q̂̇ is clipped to ±v_guard where it enters g (module docstring)."""
        return self._V[0].copy()

    @property
    def u_guard(self) -> np.ndarray:
        """The torque guard per joint: u is clipped to ±u_guard where it enters g (module docstring)."""
        return self._V[1].copy()

    @property
    def rejecting(self) -> np.ndarray:
        """Per joint: whether the last reading was rejected by the innovation gate (predicted through)."""
        return self._run > 0

    @property
    def sensor_fault(self) -> np.ndarray:
        """Per joint: ``fault_after`` or more readings in a row rejected by the gate (a sensor fault)."""
        return self._run >= self.fault_after

    @property
    def estimate(self) -> Estimate:
        """The last sample's estimate, as read-only views of the observer's buffers (no copy: they change with the
        next :meth:`update`; :meth:`update` returns a copy)."""
        return self._estimate_view

    @property
    def reading(self) -> np.ndarray:
        """The reading the last update used: the measurement, or the prediction where it was rejected (a view)."""
        return self._yv

    # ------------------------------------------------------------------ state

    def reset(self, q0) -> Estimate:
        """Restart the estimate at x̂ = [q0; 0; 0] (f̂_d = 0)."""
        q0 = as_vector(q0, self.n, "q0")
        self._X[:3] = 0.0                             # the state rows (not the scalars, not W)
        self._X[0, :self.n] = q0
        self._V[8] = self._V[9] = q0
        self._V[7] = 0.0
        self._run[:] = 0
        self.any_rejected = False
        self._V[_kernels.V_RAW], self._V[_kernels.V_CONSISTENT] = q0, 0.0
        self.initialized = True
        _kernels.smo_output(self._V, self._X, pin.crba(self._model, self._data, q0))
        return self._copy_estimate()

    @property
    def state(self) -> np.ndarray:
        """The augmented estimate [q̂; q̂̇; f̂_d] (a copy)."""
        if not self.initialized:
            raise InputError("observer", "not started: call reset(q0) or update(q, u_prev) first")
        return self._X[0, :3 * self.n].copy()

    # ------------------------------------------------------------------ one sample
    def update(self, q, u_prev) -> Estimate:
        """Advance one sample with the measured joint positions q and the torque of the last sample.

        Raises:
            InputError: q or u_prev of the wrong size or not finite (the state is left as it was).
        """
        if type(q) is _ND and type(u_prev) is _ND and q.dtype is _F64 and u_prev.dtype is _F64 and \
                q.shape == self._shape and u_prev.shape == self._shape and self.initialized:
            # float64 vectors of n: the compiled gate called directly (compiled for any strides; it checks finiteness)
            self._advance(q, u_prev, self._gate_any)
            return self._copy_estimate()
        y = fast_vector(q, self.n, "q")
        u = fast_vector(u_prev, self.n, "u_prev")
        if not self.initialized:
            return self.reset(y)
        self.advance(y, u)
        return self._copy_estimate()

    def clear(self) -> None:
        """Forget the estimate: the next :meth:`update` starts again at its reading (as the first one does)."""
        self.initialized = False

    def advance(self, y: np.ndarray, u: np.ndarray) -> None:
        """One sample, as :meth:`update` but unchecked and without a copy: for the 1 kHz loop, which has checked
        ``y`` and ``u`` already (float64 vectors of the robot's size; a non-finite entry still raises InputError with
        the state unchanged). The observer must be started (:attr:`initialized`); the result is in :attr:`estimate`
        (views that the next sample overwrites)."""
        self._advance(y, u, _kernels.gate_begin)

    def _advance(self, y, u, gate) -> None:
        """:meth:`advance` with ``gate`` the gating kernel: numba's dispatcher (any input types), or the compiled
        function for float64 vectors :meth:`update` has checked."""
        # Gate the reading (a glitch is predicted through), start the sample, count rejections and re-locks.
        V, X = self._V, self._X
        code = gate(y, u, V, X, self._I)
        if code < 0:
            as_vector(y, self.n, "q"), as_vector(u, self.n, "u_prev")   # raises with the index
        if (code or self.any_rejected) and not self.gated(code):        # (code 0 after code 0: nothing to record)
            return
        model, data, sub = self._model, self._data, self._sub
        M = pin.crba(model, data, self._yv)                             # upper triangle of M(q), for eq. (18)
        if sub == 1:                                                    # g(x̂, u) of eq. (12) from ABA
            if not self._update(V, X, pin.aba(model, data, self._qhat, self._vh, self._tau), M, 0):
                self.diverged(M)
            return
        for k in range(sub):
            if not self._update(V, X, pin.aba(model, data, self._qhat, self._vh, self._tau), M, k):
                self.diverged(M)

    # ------------------------------------------------------------------ for a loop that fuses kernels
    @property
    def buffers(self) -> tuple:
        """(V, X, I): the arrays the observer's kernels work on, layouts in :mod:`nsmo.estimation._kernels`. For a
        loop that calls those kernels itself, fused with its own (:class:`nsmo.ControlCycle`): a sample is then
        ``gate_begin`` on them, :meth:`gated` with its code, and ``smo_update`` with ABA at (q̂, :attr:`torque_input`)
        and CRBA at :attr:`reading`; :meth:`diverged` if that returns False. Written into, they change the observer."""
        return self._V, self._X, self._I

    @property
    def velocity_input(self) -> np.ndarray:
        """The guarded velocity estimate g(x̂, u) is evaluated at, this sample (a view)."""
        return self._vh

    @property
    def torque_input(self) -> np.ndarray:
        """The torque argument of g(x̂, u), u − F(q̂̇) with the guards, this sample (a view)."""
        return self._tau

    @property
    def position_estimate(self) -> np.ndarray:
        """q̂, the state's first n entries (a view: what ABA evaluates g at)."""
        return self._qhat

    def gated(self, code: int) -> bool:
        """Take the code of ``gate_begin`` (0 accepted, 2 a reading rejected and predicted through, 1 a joint
        re-locked): on a re-lock, restart the estimate at the gated reading. Returns whether the sample goes on
        (False after a re-lock: the estimate is the restarted one)."""
        self.any_rejected = code == 2
        if code == 1:
            self.reset(self._V[_kernels.V_OUT])          # a steady reading elsewhere: re-lock (module docstring)
            return False
        return True

    def diverged(self, M) -> None:
        """The estimate is not finite (only reachable with allow_unstable=True): leave the state at the last
        sub-step's start, the estimate read from it, and raise NsmoError."""
        V, X = self._V, self._X
        X[0, :3 * self.n] = X[2, :3 * self.n]
        _kernels.smo_output(V, X, M)
        raise NsmoError("observer diverged (non-finite estimate; only possible with allow_unstable=True); "
                        "state left at the last finite value")

    def _copy_estimate(self) -> Estimate:
        """The estimate as a record of its own: one copy of the buffer's rows 7–13 (s, y, q̂, q̂̇, f̂_d, τ̂_d), the
        record's arrays views of it."""
        B = self._V[7:14].copy()
        return _new_estimate(Estimate, (B[3], B[4], B[6], B[5], B[0]))
