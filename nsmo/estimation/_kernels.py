"""Compiled (numba) inner loops of the sliding mode observer and the momentum observer.

Each kernel does, in one call, the small-vector arithmetic of one step that NumPy would
spread over a dozen calls of 0.3–1 µs each. The maths is documented where it is used
(:mod:`nsmo.estimation.observer`, :mod:`nsmo.estimation.momentum`); these functions only
evaluate it, writing into preallocated buffers whose layouts are given below.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _numba
from .._numba import njit, sigma

# ---------------------------------------------------------------------------- observer
# SlidingModeObserver keeps its whole state in three arrays, so that a sample is two calls of four or five arguments
# (a numba call costs about 50 ns per argument):
# V is (19 + n, n) with rows 0 v_guard, 1 u_guard, 2 viscous, 3 Coulomb, 4 rho, 5 the guarded velocity fed to g,
#   6 g's torque argument, 7 s (of the output), 8 y of the last sample, 9 y of this one, 10 q̂, 11 q̂̇, 12 f̂_d,
#   13 τ̂_d, 14 the guarded u, 15 the innovation gate G, 16 the gated reading, 17 the last raw reading, 18 how many
#   rejected readings in a row each lay within G of the one before, then H (n rows);
# X is (5 + 3n, 7n) with rows 0 x̂ (first 3n entries), 1 the next x̂, 2 the work vector [x̂; y_a; Δy; g; u_s],
#   3 the scalars (unused, 1/ε, g guard, dt, re-lock count, σ's code, sub-steps), 4 each joint's 1/v_c (first n
#   entries), then W (3n rows):
#   x⁺ = W [x̂; y_a; Δy; g; u_s];
# I is (3, n) int64 with rows 0 consecutive rejected readings, 1 rejected readings since the start, 2 re-locks.
V_GATE, V_OUT, V_RAW, V_CONSISTENT, V_H = 15, 16, 17, 18, 19
X_SCALARS, X_INV_CV, X_W = 3, 4, 5
S_INV_EPS, S_G_GUARD, S_DT, S_RELOCK, S_KIND, S_SUB = range(1, 7)


@njit(cache=True, inline="always")
def _smo_prepare(V, X):
    """Guarded velocity estimate V[5] and the torque argument of g: V[6] = u − F(V[5])."""
    n = V.shape[1]
    for i in range(n):
        v = min(max(X[0, n + i], -V[0, i]), V[0, i])
        V[5, i] = v
        f = V[2, i] * v
        if V[3, i] != 0.0:
            f += V[3, i] * math.tanh(v * X[X_INV_CV, i])
        V[6, i] = V[14, i] - f


@njit(cache=True, inline="always")
def gate_reading(y, u, V, X, I):
    """Innovation gating: V[16] = y, except where |y − (q̂ + dt q̂̇)| > G = V[15] (a reading the arm cannot have
    reached in one period), where it is that prediction; I[0] counts each joint's consecutive rejections.

    Re-lock: V[17] holds each joint's last raw reading, V[18] how many rejected readings in a row each lay within G
    of the one before (a sensor that reads steadily elsewhere, not a glitch). When that count reaches the re-lock
    count, the estimate is what is wrong: the reading is accepted and V[18] set to −1, for the caller to restart
    the estimate there.
    Returns how many joints were rejected, or −1 (and nothing changed) if y or u is not finite."""
    n = y.shape[0]
    for i in range(n):
        if not (math.isfinite(y[i]) and math.isfinite(u[i])):
            return -1
    dt, relock = X[X_SCALARS, S_DT], X[X_SCALARS, S_RELOCK]
    bad = 0
    for i in range(n):
        pred = X[0, i] + dt * X[0, n + i]
        step = y[i] - V[V_RAW, i]
        G = V[V_GATE, i]
        if abs(y[i] - pred) > G:
            V[V_CONSISTENT, i] = V[V_CONSISTENT, i] + 1.0 if (I[0, i] > 0 and abs(step) <= G) else 0.0
            if V[V_CONSISTENT, i] >= relock:
                V[V_OUT, i] = y[i]
                I[0, i] = 0
                V[V_CONSISTENT, i] = -1.0
            else:
                V[V_OUT, i] = pred
                I[0, i] += 1
                bad += 1
        else:
            V[V_OUT, i] = y[i]
            I[0, i] = 0
            V[V_CONSISTENT, i] = 0.0
        V[V_RAW, i] = y[i]
    return bad


@njit(cache=True, inline="always")
def smo_begin(V, X, y, u):
    """Start a sample with measurement y and torque u: False (and nothing changed) if either is not finite."""
    n = V.shape[1]
    for i in range(n):
        if not (math.isfinite(y[i]) and math.isfinite(u[i])):
            return False
    for i in range(n):
        V[8, i] = V[9, i]
        V[9, i] = y[i]
        V[14, i] = min(max(u[i], -V[1, i]), V[1, i])
    _smo_prepare(V, X)
    return True


@njit(cache=True, inline="always")
def gate_begin(y, u, V, X, I):
    """One sample's start in one call (the 1 kHz loop's): :func:`gate_reading` of y, then :func:`smo_begin` with the
    gated reading; I row 1 += the joints rejected (a glitch predicted through), row 2 += the joints re-locked.
    Returns −1 (and nothing changed) if y or u is not finite, 1 if a joint re-locked (the caller restarts the
    estimate at the gated reading), 2 if a joint's reading was rejected, else 0."""
    bad = gate_reading(y, u, V, X, I)
    if bad < 0 or not smo_begin(V, X, V[V_OUT], u):
        return -1
    n = y.shape[0]
    again = 0
    for i in range(n):
        if bad and I[0, i] > 0:
            I[1, i] += 1
        if V[V_CONSISTENT, i] < 0:
            I[2, i] += 1
            again = 1
    return again if again else (2 if bad else 0)


@njit(cache=True, inline="always")
def smo_output(V, X, M):
    """q̂, q̂̇, f̂_d, s = H (q̂ − y) of this sample's reading y = V[9] (eq. 15) and τ̂_d = M f̂_d (eq. 18)
    into V[10:14] and V[7], M given by its upper triangle (as CRBA fills it).

    Returns whether the state and s are finite.
    """
    n = V.shape[1]
    ok = True
    for i in range(n):
        V[10, i] = X[0, i]
        V[11, i] = X[0, n + i]
        V[12, i] = X[0, 2 * n + i]
        ok = ok and math.isfinite(X[0, i]) and math.isfinite(X[0, n + i]) and math.isfinite(X[0, 2 * n + i])
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += V[V_H + i, j] * (X[0, j] - V[9, j])
        V[7, i] = acc
        ok = ok and math.isfinite(acc)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += (M[i, j] if i <= j else M[j, i]) * X[0, 2 * n + j]
        V[13, i] = acc
    return ok


@njit(cache=True, inline="always")
def smo_update(V, X, g, M, k):
    """Sub-step k of the sample's sub-steps: x̂ ← W [x̂; y_a; Δy; clip(g); u_s], exactly discretized; then the next
    sub-step's g input, or after the last one the outputs (:func:`smo_output` with M = M(y)).

    The measurement is interpolated, y_a = y0 + k Δy with Δy = (y − y0)/sub (first-order hold);
    u_s = −rho σ(H (q̂ − y_a)/ε) (eqs. 14–15); :func:`smo_output` then sets V[7] = s of the new estimate.
    Returns False if the new estimate is not finite.
    """
    n = V.shape[1]
    m = 3 * n
    inv_eps, g_guard = X[X_SCALARS, S_INV_EPS], X[X_SCALARS, S_G_GUARD]
    kind, sub = int(X[X_SCALARS, S_KIND]), X[X_SCALARS, S_SUB]
    for i in range(m):
        X[2, i] = X[0, i]
    for i in range(n):
        dyi = (V[9, i] - V[8, i]) / sub
        X[2, m + i] = V[8, i] + k * dyi
        X[2, m + n + i] = dyi
        X[2, m + 2 * n + i] = min(max(g[i], -g_guard), g_guard)
    for i in range(n):
        acc = 0.0                                   # s_i = (H (q̂ − y_a))_i
        for j in range(n):
            acc += V[V_H + i, j] * (X[0, j] - X[2, m + j])
        X[2, m + 3 * n + i] = -V[4, i] * sigma(kind, acc * inv_eps)
    for i in range(m):
        acc = 0.0
        for j in range(7 * n):
            acc += X[X_W + i, j] * X[2, j]
        X[1, i] = acc
    for i in range(m):
        X[0, i] = X[1, i]
    if k + 1 < sub:
        _smo_prepare(V, X)
        return True
    return smo_output(V, X, M)


# ---------------------------------------------------------------------------- momentum observer
@njit(cache=True)
def _finite_pair(y, u, n):
    """Whether the first n entries of y and u are all finite (the momentum observers' and the filter's input check)."""
    for i in range(n):
        if not (math.isfinite(y[i]) and math.isfinite(u[i])):
            return False
    return True


# MomentumObserver: V is (9, n) with rows 0 the last reading, 1 the (filtered) velocity, 2 r,
# 3 p(0), 4 the integral, 5 K_O, 6 viscous, 7 Coulomb, 8 f_d; L is an n x n work matrix;
# C holds (dt, α, then each joint's 1/v_c).

@njit(cache=True)
def momentum_velocity(V, y, u, C):
    """Filtered finite difference: q̇ ← q̇ + α ((y − y_prev)/Δt − q̇), y_prev ← y; False (nothing changed) if y or u is not finite."""
    n = V.shape[1]
    if not _finite_pair(y, u, n):
        return False
    for i in range(n):
        raw = (y[i] - V[0, i]) / C[0]
        V[1, i] = V[1, i] + C[1] * (raw - V[1, i])
        V[0, i] = y[i]
    return True


@njit(cache=True)
def momentum_drift(V, Cm, i, inv_cv):
    """Joint i's Cᵀ(q, q̇)q̇ − F(q̇) (viscous V[6], Coulomb V[7] with its 1/v_c = inv_cv) at the velocity V[1]: with u − G and
    τ_d, the rate of the generalized momentum (the momentum observer's and the Kalman filter's model)."""
    v = V[1, i]
    ctv = 0.0
    for j in range(V.shape[1]):
        ctv += Cm[j, i] * V[1, j]
    f = V[6, i] * v
    if V[7, i] != 0.0:
        f += V[7, i] * math.tanh(v * inv_cv)
    return ctv - f


@njit(cache=True)
def momentum(M, V, i):
    """Joint i's generalized momentum (M q̇)_i at the velocity V[1] (M's upper triangle, as CRBA fills it)."""
    p = 0.0
    for j in range(V.shape[1]):
        p += (M[i, j] if i <= j else M[j, i]) * V[1, j]
    return p


@njit(cache=True)
def momentum_residual(V, u, Cm, G, M, L, C):
    """r ← K_O (M q̇ − p(0) − ∫(u + Cᵀq̇ − G − F(q̇) + r)), then f_d = M⁻¹ r (Cholesky; M upper triangle as CRBA fills it)."""
    n = V.shape[1]
    dt = C[0]
    for i in range(n):
        V[4, i] = V[4, i] + (u[i] - G[i] + momentum_drift(V, Cm, i, C[2 + i]) + V[2, i]) * dt
    for i in range(n):
        V[2, i] = V[5, i] * (momentum(M, V, i) - V[3, i] - V[4, i])
    spd_solve(M, L, V[2], V[8])


@njit(cache=True)
def spd_solve(M, L, b, x):
    """x = M⁻¹ b for a symmetric positive definite M given by its upper triangle (as CRBA fills it): Cholesky
    M = L Lᵀ into the work matrix L, then two triangular solves."""
    n = b.shape[0]
    for i in range(n):
        for j in range(i + 1):
            acc = M[j, i]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = math.sqrt(acc) if i == j else acc / L[j, j]
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * x[k]
        x[i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]


# ---------------------------------------------------------------------------- disturbance Kalman filter
# DisturbanceKalmanFilter: V is (9, n) with rows 0 the last reading, 1 the raw velocity (y − y_prev)/Δt, 2 τ̂_d,
# 3 p̂, 4 and 5 the steady-state gains (p, τ) per joint, 6 viscous, 7 Coulomb, 8 f̂_d; L an n x n work matrix;
# C holds (dt, then each joint's 1/v_c).

@njit(cache=True)
def kalman_velocity(V, y, u, C):
    """q̇ ← (y − y_prev)/Δt, y_prev ← y; False (nothing changed) if y or u is not finite."""
    n = V.shape[1]
    if not _finite_pair(y, u, n):
        return False
    for i in range(n):
        V[1, i] = (y[i] - V[0, i]) / C[0]
        V[0, i] = y[i]
    return True


@njit(cache=True)
def kalman_update(V, u, Cm, G, M, L, C):
    """One predict–correct step of the momentum Kalman filter: p⁻ = p̂ + Δt (u − G − F(q̇) + Cᵀq̇ + τ̂_d),
    e = M q̇ − p⁻, p̂ = p⁻ + K_p e, τ̂_d ← τ̂_d + K_τ e; then f̂_d = M⁻¹ τ̂_d."""
    n = V.shape[1]
    dt = C[0]
    for i in range(n):
        V[3, i] = V[3, i] + dt * (u[i] - G[i] + momentum_drift(V, Cm, i, C[1 + i]) + V[2, i])
    for i in range(n):
        e = momentum(M, V, i) - V[3, i]
        V[3, i] = V[3, i] + V[4, i] * e
        V[2, i] = V[2, i] + V[5, i] * e
    spd_solve(M, L, V[2], V[8])


@_numba.once
def warm_up() -> None:
    """Compile the observers' kernels (or load them from numba's cache) so the first sample is not slow."""
    _numba.warm_up()
    n = 1
    z, zz = np.zeros(n), np.zeros((n, n))
    ro = np.zeros(n)
    ro.flags.writeable = False
    V, X, I = np.ones((V_H + n, n)), np.zeros((X_W + 3 * n, 7 * n)), np.zeros((3, n), dtype=np.int64)
    X[X_SCALARS, :7] = 1.0
    X[X_INV_CV, :n] = 1.0
    smo_begin(V, X, z, z)
    for v in (z, ro):
        gate_begin(v, z, V, X, I)
    smo_update(V, X, z, zz, 0)
    smo_output(V, X, zz)
    Vm, Cm = np.ones((9, n)), np.ones(3)
    momentum_velocity(Vm, z, z, Cm)
    momentum_residual(Vm, z, zz, z, np.ones((n, n)), zz.copy(), Cm)
    kalman_velocity(Vm, z, z, Cm)
    kalman_update(Vm, z, zz, z, np.ones((n, n)), zz.copy(), Cm)
