"""Compiled (numba) inner loops of the control cycle and of the simulated plant.

Each kernel does, in one call, the small-vector arithmetic of one step that NumPy would
spread over a dozen calls of 0.3–1 µs each. The maths is documented where it is used
(:mod:`nsmo.observer`, :mod:`nsmo.controller`, :mod:`nsmo.protection`,
:mod:`nsmo.environment`, :mod:`nsmo.simulation`); these functions only evaluate it.
They write into preallocated buffers. A numba call costs about 50 ns per argument, so
each object keeps its vectors as the rows of one or two buffers (layouts below) and the
kernels take few arguments. Switching functions are selected by code: 0 sign, 1 sat,
2 tanh (:func:`nsmo.switching.switching_code`).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

# Compiled kernels are cached in the user's cache folder, not beside the installed sources:
# files numba writes into site-packages/nsmo/__pycache__ are unknown to pip, survive an
# uninstall and would leave a stray namespace package "nsmo" behind. (Takes effect when
# nsmo is imported before numba, as usual; NUMBA_CACHE_DIR set by the user wins.)
os.environ.setdefault(
    "NUMBA_CACHE_DIR", str(Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "nsmo" / "numba"))

from numba import njit  # noqa: E402


@njit(cache=True)
def _sigma(kind, z):
    if kind == 0:
        return 1.0 if z > 0 else (-1.0 if z < 0 else 0.0)
    if kind == 1:
        return min(1.0, max(-1.0, z))
    return math.tanh(z)


@njit(cache=True)
def _sign(x):
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


@njit(cache=True)
def all_finite(a, b):
    """True if every entry of the vectors a and b is finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    for i in range(b.shape[0]):
        if not math.isfinite(b[i]):
            return False
    return True


@njit("boolean(float64[::1], float64[::1], float64[::1], float64[::1], int64)", cache=True)
def vectors_ok(a, b, c, d, n):
    """True if a, b, c and d all have n entries, all finite (typed: other dtypes raise TypeError)."""
    if a.shape[0] != n or b.shape[0] != n or c.shape[0] != n or d.shape[0] != n:
        return False
    return all_finite(a, b) and all_finite(c, d)


# ---------------------------------------------------------------------------- observer
# SlidingModeObserver: V is (15, n) with rows 0 v_guard, 1 u_guard, 2 viscous, 3 Coulomb, 4 rho,
# 5 the guarded velocity fed to g, 6 g's torque argument, 7 s, 8 y of the last sample, 9 y of
# this one, 10 q̂, 11 q̂̇, 12 f̂_d, 13 τ̂_d, 14 the guarded u; X is (3, 7n) with rows 0 x̂ (first
# 3n entries), 1 the next x̂, 2 the work vector [x̂; y_a; Δy; g; u_s]; C holds the scalars
# (1/v_c, 1/ε, g guard).

@njit(cache=True)
def _smo_prepare(V, X, inv_cv):
    """Guarded velocity estimate V[5] and the torque argument of g: V[6] = u − F(V[5])."""
    n = V.shape[1]
    for i in range(n):
        v = min(max(X[0, n + i], -V[0, i]), V[0, i])
        V[5, i] = v
        f = V[2, i] * v
        if V[3, i] != 0.0:
            f += V[3, i] * math.tanh(v * inv_cv)
        V[6, i] = V[14, i] - f


@njit(cache=True)
def smo_begin(V, X, y, u, C):
    """Start a sample with measurement y and torque u: False (and nothing changed) if either is not finite."""
    n = V.shape[1]
    for i in range(n):
        if not (math.isfinite(y[i]) and math.isfinite(u[i])):
            return False
    for i in range(n):
        V[8, i] = V[9, i]
        V[9, i] = y[i]
        V[14, i] = min(max(u[i], -V[1, i]), V[1, i])
    _smo_prepare(V, X, C[0])
    return True


@njit(cache=True)
def smo_output(V, X, M):
    """q̂, q̂̇, f̂_d and τ̂_d = M f̂_d (eq. 18) into V[10:14], M given by its upper triangle (as CRBA fills it).

    Returns whether the state and s are finite.
    """
    n = V.shape[1]
    ok = True
    for i in range(n):
        V[10, i] = X[0, i]
        V[11, i] = X[0, n + i]
        V[12, i] = X[0, 2 * n + i]
        ok = ok and math.isfinite(X[0, i]) and math.isfinite(X[0, n + i]) and math.isfinite(X[0, 2 * n + i])
        ok = ok and math.isfinite(V[7, i])
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += (M[i, j] if i <= j else M[j, i]) * X[0, 2 * n + j]
        V[13, i] = acc
    return ok


@njit(cache=True)
def smo_update(V, X, W, H, g, M, k, sub, kind, C):
    """Sub-step k of ``sub``: x̂ ← W [x̂; y_a; Δy; clip(g); u_s], exactly discretized; then the next
    sub-step's g input, or after the last one the outputs (:func:`smo_output` with M = M(y)).

    The measurement is interpolated, y_a = y0 + k Δy with Δy = (y − y0)/sub (first-order hold);
    u_s = −rho σ(H (q̂ − y_a)/ε) (eqs. 14–15); V[7] receives s = H (q̂ − y_a). Returns False if
    the new estimate is not finite.
    """
    n = V.shape[1]
    m = 3 * n
    inv_eps, g_guard = C[1], C[2]
    for i in range(m):
        X[2, i] = X[0, i]
    for i in range(n):
        dyi = (V[9, i] - V[8, i]) / sub
        X[2, m + i] = V[8, i] + k * dyi
        X[2, m + n + i] = dyi
        X[2, m + 2 * n + i] = min(max(g[i], -g_guard), g_guard)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += H[i, j] * (X[0, j] - X[2, m + j])
        V[7, i] = acc
        X[2, m + 3 * n + i] = -V[4, i] * _sigma(kind, acc * inv_eps)
    for i in range(m):
        acc = 0.0
        for j in range(7 * n):
            acc += W[i, j] * X[2, j]
        X[1, i] = acc
    for i in range(m):
        X[0, i] = X[1, i]
    if k + 1 < sub:
        _smo_prepare(V, X, C[0])
        return True
    return smo_output(V, X, M)


# ---------------------------------------------------------------------------- momentum observer
# MomentumObserver: V is (9, n) with rows 0 the last reading, 1 the (filtered) velocity, 2 r,
# 3 p(0), 4 the integral, 5 K_O, 6 viscous, 7 Coulomb, 8 f_d; L is an n x n work matrix;
# C holds (dt, α, 1/v_c).

@njit(cache=True)
def momentum_velocity(V, y, u, C):
    """Filtered finite difference: q̇ ← q̇ + α ((y − y_prev)/Δt − q̇), y_prev ← y; False (nothing changed) if y or u is not finite."""
    n = V.shape[1]
    for i in range(n):
        if not (math.isfinite(y[i]) and math.isfinite(u[i])):
            return False
    for i in range(n):
        raw = (y[i] - V[0, i]) / C[0]
        V[1, i] = V[1, i] + C[1] * (raw - V[1, i])
        V[0, i] = y[i]
    return True


@njit(cache=True)
def momentum_residual(V, u, Cm, G, M, L, C):
    """r ← K_O (M q̇ − p(0) − ∫(u + Cᵀq̇ − G − F(q̇) + r)), then f_d = M⁻¹ r (Cholesky; M upper triangle as CRBA fills it)."""
    n = V.shape[1]
    dt, inv_cv = C[0], C[2]
    for i in range(n):
        v = V[1, i]
        ctv = 0.0
        for j in range(n):
            ctv += Cm[j, i] * V[1, j]
        f = V[6, i] * v
        if V[7, i] != 0.0:
            f += V[7, i] * math.tanh(v * inv_cv)
        beta = G[i] + f - ctv
        V[4, i] = V[4, i] + (u[i] - beta + V[2, i]) * dt
    for i in range(n):
        p = 0.0
        for j in range(n):
            p += (M[i, j] if i <= j else M[j, i]) * V[1, j]
        V[2, i] = V[5, i] * (p - V[3, i] - V[4, i])
    # Cholesky M = L Lᵀ, then two triangular solves for f_d.
    for i in range(n):
        for j in range(i + 1):
            acc = M[j, i]
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            L[i, j] = math.sqrt(acc) if i == j else acc / L[j, j]
    for i in range(n):
        acc = V[2, i]
        for k in range(i):
            acc -= L[i, k] * V[8, k]
        V[8, i] = acc / L[i, i]
    for i in range(n - 1, -1, -1):
        acc = V[8, i]
        for k in range(i + 1, n):
            acc -= L[k, i] * V[8, k]
        V[8, i] = acc / L[i, i]


# ---------------------------------------------------------------------------- controller
# SlidingModeController: P stacks G, (A + K)·dt, B⁺K and B⁺L̄₁ (zero-padded) into (6n, 2n); V is
# (8, 2n) with rows 0 the integral of eq. (24), 1 ŝ, 2 ς, 3 σ₃₀ρ, 4 viscous, 5 Coulomb (first n
# entries), 6 a = B⁺Û_κ, 7 F(q̂̇) (first n); C holds (1/ε, 1/v_c).

@njit(cache=True)
def smc_step(qd, vd, ad, qh, vh, y, P, V, kind, C):
    """Eqs. (23)–(30) on the estimate: ŝ, the integral of (A + K)ς, a = B⁺Û_κ and F(q̂̇)."""
    n = qh.shape[0]
    m = 2 * n
    inv_eps, inv_cv = C[0], C[1]
    for i in range(n):
        V[2, i] = qd[i] - qh[i]
        V[2, n + i] = vd[i] - vh[i]
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += P[i, j] * (V[2, j] - V[0, j])
        V[1, i] = acc
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += P[m + i, j] * V[2, j]
        V[0, i] += acc
    for i in range(n):
        acc = ad[i] + V[3, i] * _sigma(kind, V[1, n + i] * inv_eps)
        for j in range(m):
            acc -= P[2 * m + i, j] * V[2, j]
        for j in range(n):
            acc -= P[2 * m + n + i, j] * (y[j] - qh[j])
        V[6, i] = acc
        f = V[4, i] * vh[i]
        if V[5, i] != 0.0:
            f += V[5, i] * math.tanh(vh[i] * inv_cv)
        V[7, i] = f


# ---------------------------------------------------------------------------- protection
# Protection: R is (5, n) with rows 0 τ_s, 1 |k_s|, 2 δ, 3 k, 4 the effort limits the bounds rise
# to during a return. Flags: F rows 0 τ_s, 1 release levels; I rows 0 samples above τ_s, 1 samples
# flagged. Label codes: 0 none, 1 ball pushing, 2 rope pulling.

@njit(cache=True)
def flag_step(tau_hat, F, flags, I, on_steps, hold_steps):
    """Fig. 5's flag with debounce, hysteresis and hold, in place; returns whether any flag is up."""
    anyf = False
    for i in range(tau_hat.shape[0]):
        mag = abs(tau_hat[i])
        I[0, i] = I[0, i] + 1 if mag > F[0, i] else 0
        if flags[i]:
            I[1, i] += 1
            if mag < F[1, i] and I[1, i] >= hold_steps:
                flags[i] = False
        else:
            I[1, i] = 0
            if I[0, i] > on_steps:
                flags[i] = True
        anyf = anyf or flags[i]
    return anyf


@njit(cache=True)
def react_step(tau, v, side, flags, q_meas, R, v_zero, delta_t, yielding, out, codes):
    """Table I on every joint (label codes, kept where flagged) and, if ``yielding``, eqs. (38)–(39).

    out rows receive q̃_d = q + Δt q̃̇_d, q̃̇_d and q̃̈_d = 0, with
    q̃̇_d,i = l_s,i q̂̇_i e^{min(k_s,i(|τ̂_i| − τ_s,i), 5)} on flagged joints that move
    (|q̂̇_i| > v_zero, Remark 1) and 0 elsewhere; l_s,i = sgn τ̂_i sgn q̂̇_i, k_s,i = l_s,i |k_s,i|.
    """
    for i in range(tau.shape[0]):
        st, sv, sp = _sign(tau[i]), _sign(v[i]), _sign(side[i])
        codes[i] = 0 if (not flags[i] or sp == 0 or st == 0) else (1 if sp == st else 2)
        if yielding:
            vr = 0.0
            if flags[i] and abs(v[i]) > v_zero:
                l_s = st * sv
                vr = l_s * v[i] * math.exp(min(l_s * R[1, i] * (abs(tau[i]) - R[0, i]), 5.0))
            out[0, i] = q_meas[i] + delta_t * vr
            out[1, i] = vr
            out[2, i] = 0.0


@njit(cache=True)
def hermite_step(q_d, v_d, a_d, dq, dv, s, T, out):
    """The return blend: out rows = (q_d, q̇_d, q̈_d) plus the cubic Hermite offset from (dq, dv) at s = 0 to 0 at s = 1."""
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    d00, d10 = (6 * s**2 - 6 * s) / T, (3 * s**2 - 4 * s + 1) / T
    dd00, dd10 = (12 * s - 6) / T**2, (6 * s - 4) / T**2
    for i in range(q_d.shape[0]):
        out[0, i] = q_d[i] + (dq[i] * h00 + dv[i] * T * h10)
        out[1, i] = v_d[i] + (dq[i] * d00 + dv[i] * T * d10)
        out[2, i] = a_d[i] + (dq[i] * dd00 + dv[i] * T * dd10)


@njit(cache=True)
def bound_step(u, tau, flags, bias, R, mask_mode, s_return, out_u, out_b):
    """Eqs. (35)–(36) about ``bias``: u_δ = δ e^{−|k τ̂|}, raised towards the effort limits by the
    smoothstep of ``s_return`` (≥ 0 during a return, < 0 otherwise), on the joints the mask mode
    selects (0 all, 1 flagged or returning, 2 all); out_b = ∞ on the others."""
    for i in range(u.shape[0]):
        b = R[2, i] * math.exp(-abs(R[3, i] * tau[i]))
        if s_return >= 0.0:
            b = b + (R[4, i] - b) * (3 * s_return**2 - 2 * s_return**3)
        if mask_mode == 1 and not (flags[i] or s_return >= 0.0):
            b = math.inf
        out_b[i] = b
        w = u[i] - bias[i]
        out_u[i] = bias[i] + min(max(w, -b), b)


# ---------------------------------------------------------------------------- environment
# A frame's rotation R, origin p and 6 x n Jacobian J6 (LOCAL_WORLD_ALIGNED, from Pinocchio) give
# a point's position, velocity and 3 x n Jacobian.

@njit(cache=True)
def same(a, b):
    """True if the vectors a and b are equal entry by entry."""
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return False
    return True


@njit(cache=True)
def point_jacobian(R, p, J6, offset, v, out_p, out_pdot, J):
    """The point p + R offset: world position, velocity J v and J = J_lin − [r]× J_ang (r = R offset)."""
    n = J6.shape[1]
    r = np.empty(3)
    for k in range(3):
        r[k] = R[k, 0] * offset[0] + R[k, 1] * offset[1] + R[k, 2] * offset[2]
        out_p[k] = p[k] + r[k]
    for j in range(n):
        wx, wy, wz = J6[3, j], J6[4, j], J6[5, j]
        J[0, j] = J6[0, j] - (r[1] * wz - r[2] * wy)
        J[1, j] = J6[1, j] - (r[2] * wx - r[0] * wz)
        J[2, j] = J6[2, j] - (r[0] * wy - r[1] * wx)
    for k in range(3):
        acc = 0.0
        for j in range(n):
            acc += J[k, j] * v[j]
        out_pdot[k] = acc


@njit(cache=True)
def rope_force(R, p, J6, offset, v, anchor, length, stiffness, damping, tau):
    """A rope from the point to the anchor: tension max(k (ℓ − ℓ₀) − c ṗ·û, 0) and tau = Jᵀ(tension û);
    returns the tension, or −1 (tau untouched) while the rope is slack."""
    n = J6.shape[1]
    P, pdot, J = np.empty(3), np.empty(3), np.empty((3, n))
    point_jacobian(R, p, J6, offset, v, P, pdot, J)
    d = anchor - P
    ell = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    if ell <= length or ell == 0.0:
        return -1.0
    u = d / ell
    tension = max(stiffness * (ell - length) - damping * (pdot[0] * u[0] + pdot[1] * u[1] + pdot[2] * u[2]), 0.0)
    for j in range(n):
        tau[j] = tension * (J[0, j] * u[0] + J[1, j] * u[1] + J[2, j] * u[2])
    return tension


@njit(cache=True)
def ball_contact(R, p, J6, seg_a, seg_b, z, v, reach, stiffness, damping, mass, tau, acc):
    """Hunt–Crossley contact of a ball z = [c, ċ] with the link capsule from seg_a to seg_b (frame points).

    F = max(k δ^1.5 (1 + α δ̇), 0) with δ = reach − (distance from c to the segment); tau = Jᵀ(−F n̂)
    at the nearest segment point, acc = F n̂ / mass. Returns F, or −1 (outputs untouched) without contact.
    """
    n = J6.shape[1]
    a, b = np.empty(3), np.empty(3)
    for k in range(3):
        a[k] = p[k] + R[k, 0] * seg_a[0] + R[k, 1] * seg_a[1] + R[k, 2] * seg_a[2]
        b[k] = p[k] + R[k, 0] * seg_b[0] + R[k, 1] * seg_b[1] + R[k, 2] * seg_b[2]
    ab = b - a
    c = z[:3]
    s = (((c[0] - a[0]) * ab[0] + (c[1] - a[1]) * ab[1] + (c[2] - a[2]) * ab[2])
         / max(ab[0] ** 2 + ab[1] ** 2 + ab[2] ** 2, 1e-12))
    s = min(max(s, 0.0), 1.0)
    near = a + s * ab
    d = c - near
    dist = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    pen = reach - dist
    if pen <= 0 or dist == 0.0:
        return -1.0
    nrm = d / dist
    offset = np.empty(3)
    for k in range(3):
        offset[k] = R[0, k] * (near[0] - p[0]) + R[1, k] * (near[1] - p[1]) + R[2, k] * (near[2] - p[2])
    P, pdot, J = np.empty(3), np.empty(3), np.empty((3, n))
    point_jacobian(R, p, J6, offset, v, P, pdot, J)
    pen_rate = -((z[3] - pdot[0]) * nrm[0] + (z[4] - pdot[1]) * nrm[1] + (z[5] - pdot[2]) * nrm[2])
    F = max(stiffness * pen ** 1.5 * (1.0 + damping * pen_rate), 0.0)
    for j in range(n):
        tau[j] = -F * (J[0, j] * nrm[0] + J[1, j] * nrm[1] + J[2, j] * nrm[2])
    for k in range(3):
        acc[k] = F * nrm[k] / mass
    return F


@njit(cache=True)
def friction_state(v, S, C):
    """Plant friction level S[3]: static S[0] after resting C[2] s (time at rest S[2]) below C[1] rad/s,
    Coulomb S[1] otherwise; C[0] = dt."""
    for i in range(v.shape[0]):
        S[2, i] = S[2, i] + C[0] if abs(v[i]) < C[1] else 0.0
        S[3, i] = max(S[0, i], S[1, i]) if S[2, i] >= C[2] else S[1, i]


# ---------------------------------------------------------------------------- plant

@njit(cache=True)
def quantize(q, step, out):
    """Encoder reading: q rounded to a multiple of step (round half to even, as numpy.round)."""
    for i in range(q.shape[0]):
        out[i] = np.round(q[i] / step) * step


@njit(cache=True)
def _plant_torque(B, C, first):
    """Stage torque B[4] = u + F_plant(vs) − F_model(vs) at the stage velocity vs = B[3]."""
    inv_cv, inv_veps = C[1], C[2]
    for i in range(B.shape[1]):
        vs = B[3, i]
        fp = -B[17, i] * math.tanh(vs * inv_veps)
        fm = B[7, i] * vs
        if B[8, i] != 0.0:
            fm += B[8, i] * math.tanh(vs * inv_cv)
        B[4, i] = B[5, i] + fp - fm
        if first:
            B[6, i] = fp


@njit(cache=True)
def plant_start(B, u, level, C):
    """Start a control period of the plant's RK4 (see :func:`plant_stage`): u and the friction level
    held over it, stage 0 at (q, v)."""
    for i in range(B.shape[1]):
        B[5, i] = u[i]
        B[17, i] = level[i]
        B[2, i] = B[0, i]
        B[3, i] = B[1, i]
    _plant_torque(B, C, True)


@njit(cache=True)
def plant_stage(B, j, a, C):
    """One stage of the plant's classical RK4 on the rows of B (see :class:`nsmo.simulation.Plant`).

    Rows: 0 q, 1 v (state), 2 qs, 3 vs (stage state), 4 tau (stage torque), 5 u, 6 the plant
    friction at the period's start, 7 model viscous, 8 model Coulomb, 9–12 the stage velocities,
    13–16 the stage accelerations, 17 the plant friction level; C = (h, 1/v_c, 1/v_eps).
    Takes the acceleration a of stage j = 0..3 and moves to stage j + 1 (after stage 3:
    q, v += h/6 (k1 + 2k2 + 2k3 + k4) and stage 0 of the next step). Then tau = u + F_plant(vs)
    − F_model(vs): the friction the plant has beyond the model (F_plant = −level tanh(vs / v_eps))
    minus the model's own F = F_v vs + F_c tanh(vs / v_c), which Pinocchio's ABA does not include.
    """
    n = B.shape[1]
    h = C[0]
    for i in range(n):
        B[9 + j, i] = B[3, i]
        B[13 + j, i] = a[i]
    for i in range(n):
        if j == 3:
            B[0, i] += h / 6.0 * (B[9, i] + 2.0 * B[10, i] + 2.0 * B[11, i] + B[12, i])
            B[1, i] += h / 6.0 * (B[13, i] + 2.0 * B[14, i] + 2.0 * B[15, i] + B[16, i])
            B[2, i] = B[0, i]
            B[3, i] = B[1, i]
        else:
            c = h if j == 2 else 0.5 * h
            B[2, i] = B[0, i] + c * B[9 + j, i]
            B[3, i] = B[1, i] + c * B[13 + j, i]
    _plant_torque(B, C, False)


_warm = False


def warm_up() -> None:
    """Compile every kernel (or load it from numba's cache) so the first control step is not slow.

    Each kernel is compiled for the argument types it meets in the loop: the estimate, the
    plant state and the quiet flags reach some as read-only views, and Pinocchio's rotations
    are Fortran-ordered.
    """
    global _warm
    if _warm:
        return
    _warm = True
    n = 1
    z, zz, e3, j6 = np.zeros(n), np.zeros((n, n)), np.zeros(3), np.zeros((6, n))
    ro = np.zeros(n)
    ro.flags.writeable = False
    fl, fl_ro = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
    fl_ro.flags.writeable = False
    Rf = np.asfortranarray(np.eye(3))
    for v in (z, ro):
        all_finite(v, v)
        same(v, z)
        quantize(v, 1.0, z.copy())
        friction_state(v, np.zeros((4, n)), np.ones(3))
        smc_step(z, z, z, v, v, z, np.zeros((6 * n, 2 * n)), np.zeros((8, 2 * n)), 1, np.ones(2))
        flag_step(v, np.ones((2, n)), fl.copy(), np.zeros((2, n), dtype=np.int64), 0, 0)
        react_step(v, v, z, fl, z, np.ones((5, n)), 0.0, 0.0, True, np.zeros((3, n)), np.zeros(n, dtype=np.int8))
        point_jacobian(Rf, e3, j6, e3, v, e3.copy(), e3.copy(), np.zeros((3, n)))
    for flags in (fl, fl_ro):
        bound_step(z, ro, flags, z, np.ones((5, n)), 0, -1.0, z.copy(), z.copy())
        bound_step(z, z, flags, z, np.ones((5, n)), 0, -1.0, z.copy(), z.copy())
    vectors_ok(z, z, z, z, n)
    V, X, C = np.ones((15, n)), np.zeros((3, 7 * n)), np.ones(3)
    smo_begin(V, X, z, z, C)
    smo_update(V, X, np.zeros((3 * n, 7 * n)), zz, z, zz, 0, 1, 1, C)
    smo_output(V, X, zz)
    Vm, Cm = np.ones((9, n)), np.ones(3)
    momentum_velocity(Vm, z, z, Cm)
    momentum_residual(Vm, z, zz, z, np.ones((n, n)), zz.copy(), Cm)
    hermite_step(z, z, z, z, z, 0.5, 1.0, np.zeros((3, n)))
    rope_force(Rf, e3, j6, e3, z, e3, 1.0, 1.0, 1.0, z.copy())
    ball_contact(Rf, e3, j6, e3, e3, np.zeros(6), z, 1.0, 1.0, 1.0, 1.0, z.copy(), e3.copy())
    plant_start(np.zeros((18, n)), z, z, np.ones(3))
    plant_stage(np.zeros((18, n)), 0, z, np.ones(3))
