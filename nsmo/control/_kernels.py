"""Compiled (numba) inner loops of the controller, the reaction and the control cycle.

The maths is documented where it is used (:mod:`nsmo.control.controller`,
:mod:`nsmo.control.reaction`, :mod:`nsmo.control.cycle`); these functions only
evaluate it, writing into preallocated buffers whose layouts are given below.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _numba
from .._numba import all_finite, njit, sigma
from ..detect._kernels import band_step
from ..estimation._kernels import gate_begin, smo_update


@njit(cache=True)
def _sign(x):
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


@njit("boolean(float64[::1], float64[::1], float64[::1], float64[::1], int64)", cache=True)
def vectors_ok(a, b, c, d, n):
    """True if a, b, c and d all have n entries, all finite (typed: other dtypes raise TypeError)."""
    if a.shape[0] != n or b.shape[0] != n or c.shape[0] != n or d.shape[0] != n:
        return False
    return all_finite(a, b) and all_finite(c, d)


# SlidingModeController keeps the law in one (15 + 6n, 2n) buffer V, so that its kernels take few arguments: rows
# 0 the integral of eq. (24), 1 ŝ, 2 ς, 3 σ₃₀ρ, 4 viscous, 5 Coulomb (first n entries; then each joint's 1/v_c),
# 6 a = B⁺Û_κ, 7 F(q̂̇) (first n), 8 this period's increment of the integral, 9 (1/ε), 10 (σ's code, whether the law
# compensates τ̂_d), 11 the torque of eq. (28) (first n), 12–14 the fused period's reference q_d, q̇_d, q̈_d (first
# n), then P: G, (A + K)·dt, B⁺K and B⁺L̄₁ (zero-padded), 6n rows.
C_SCALARS, C_FLAGS, C_U, C_REF, C_P = 9, 10, 11, 12, 15


# ---------------------------------------------------------------------------- the fused period
# ControlCycle's everyday period (tracking, no flag up, Fig. 5's band alone, one observer sub-step) as three calls
# around its three Pinocchio calls, on the observer's (V, X, I), the flag's (F, flags, I) and the controller's V
# (layouts in nsmo.estimation._kernels, nsmo.detect._kernels and below): what the objects' own methods compute in
# six, bit for bit.

@njit("int64(float64[::1], float64[::1], float64[::1], float64[::1], float64[::1], float64[:, ::1], float64[:, ::1], "
      "int64[:, ::1], float64[:, ::1])", cache=True)
def cycle_begin(y, q_d, v_d, a_d, u, V, X, I, C):
    """The period's inputs checked (n entries each, all finite), the reference kept in the controller's buffer C
    (rows 12–14) and the observer's sample begun (``gate_begin``). Returns −2 (nothing changed) if an input is not n
    finite numbers, else ``gate_begin``'s code (−1, nothing changed, would be a non-finite y or u again). Its
    signature admits contiguous, writable float64 vectors only: anything else is a TypeError before it runs (the
    caller then takes its checked path)."""
    n = V.shape[1]
    if y.shape[0] != n or q_d.shape[0] != n or v_d.shape[0] != n or a_d.shape[0] != n or u.shape[0] != n:
        return -2
    for i in range(n):
        if not (math.isfinite(y[i]) and math.isfinite(q_d[i]) and math.isfinite(v_d[i]) and math.isfinite(a_d[i])
                and math.isfinite(u[i])):
            return -2
    for i in range(n):
        C[C_REF, i], C[C_REF + 1, i], C[C_REF + 2, i] = q_d[i], v_d[i], a_d[i]
    return gate_begin(y, u, V, X, I)


@njit(cache=True)
def cycle_quiet(g, M, V, X, F, flags, I, C):
    """The observer's sub-step with g = ABA(q̂, q̂̇, τ) and M = CRBA(y) (``smo_update``), Fig. 5's band on the new
    τ̂_d (``band_step``), and while no flag is up the law on the reference ``cycle_begin`` kept (``smc_step``: RNEA
    follows). Returns −1 if the estimate is not finite (nothing else done), 1 if a flag is up (the law not
    evaluated: the reaction decides the reference), else 0."""
    if not smo_update(V, X, g, M, 0):
        return -1
    if band_step(V[13], F, flags, I):
        return 1
    n = V.shape[1]
    smc_step(C[C_REF, :n], C[C_REF + 1, :n], C[C_REF + 2, :n], V[10], V[11], V[9], C)
    return 0


@njit(cache=True)
def cycle_finish(r, C, V, lim, out):
    """Eq. (28) from RNEA's r with the observer's τ̂_d (V row 13), saturated at ±lim into out (``smc_finish_saturate``)."""
    return smc_finish_saturate(r, C, V[13], lim, out)


@njit(cache=True)
def cycle_law(r, C, V):
    """Eq. (28) from RNEA's r with the observer's τ̂_d (V row 13), unsaturated (``smc_finish``): for a period the
    bounds of eqs. (35)–(36) act in (a return), which then bound and saturate it."""
    smc_finish(r, C, V[13])


# ---------------------------------------------------------------------------- controller (its buffer's layout above)

@njit(cache=True, inline="always")
def smc_step(qd, vd, ad, qh, vh, y, V):
    """Eqs. (23)–(30) on the estimate: ŝ, the integral of (A + K)ς, a = B⁺Û_κ and F(q̂̇)."""
    n = qh.shape[0]
    m = 2 * n
    inv_eps, kind = V[C_SCALARS, 0], int(V[C_FLAGS, 0])
    for i in range(n):
        V[2, i] = qd[i] - qh[i]
        V[2, n + i] = vd[i] - vh[i]
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += V[C_P + i, j] * (V[2, j] - V[0, j])
        V[1, i] = acc
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += V[C_P + m + i, j] * V[2, j]
        V[0, i] += acc
        V[8, i] = acc
    for i in range(n):
        acc = ad[i] + V[3, i] * sigma(kind, V[1, n + i] * inv_eps)
        for j in range(m):
            acc -= V[C_P + 2 * m + i, j] * V[2, j]
        for j in range(n):
            acc -= V[C_P + 2 * m + n + i, j] * (y[j] - qh[j])
        V[6, i] = acc
        f = V[4, i] * vh[i]
        if V[5, i] != 0.0:
            f += V[5, i] * math.tanh(vh[i] * V[5, n + i])
        V[7, i] = f


@njit(cache=True, inline="always")
def smc_finish(r, V, tau_d):
    """V[11] = r + F(q̂̇) (eq. 28, r = M(q̂) a + C(q̂, q̂̇) q̂̇ + G(q̂) from RNEA, F in V row 7), less τ̂_d where the
    gains compensate the disturbance."""
    compensate = V[C_FLAGS, 1] != 0.0
    for i in range(r.shape[0]):
        V[C_U, i] = r[i] + V[7, i] - (tau_d[i] if compensate else 0.0)


@njit(cache=True, inline="always")
def smc_finish_saturate(r, V, tau_d, lim, out):
    """:func:`smc_finish`, then :func:`saturate_step` of its torque into out (the period no bound acts: one call)."""
    smc_finish(r, V, tau_d)
    return saturate_step(V[C_U, :r.shape[0]], lim, V, out)


@njit(cache=True, inline="always")
def saturate_step(u, lim, V, out):
    """out = u clipped to ±lim (the effort limits); where a joint saturates, this period's increment of the
    controller's integral (V row 8, as smc_step left it) is taken back on its two rows (anti-windup by
    conditional integration). Returns whether any joint saturated."""
    n = u.shape[0]
    hit = False
    for i in range(n):
        x = u[i]
        if x > lim[i] or x < -lim[i]:
            out[i] = lim[i] if x > 0 else -lim[i]
            V[0, i] -= V[8, i]
            V[0, n + i] -= V[8, n + i]
            hit = True
        else:
            out[i] = x
    return hit


@njit(cache=True)
def rate_step(u_pre, lim, prev, rate_dt, V, unwind, out):
    """out (the saturated command) clipped to prev ± rate_dt (the drives' torque-rate limits over one period); where
    that clips a joint the saturation had left alone, and ``unwind``, this period's increment of the controller's
    integral is taken back there as :func:`saturate_step` does. Returns whether any joint was clipped."""
    n = out.shape[0]
    hit = False
    for i in range(n):
        lo, hi = prev[i] - rate_dt[i], prev[i] + rate_dt[i]
        x = out[i]
        if x > hi or x < lo:
            out[i] = hi if x > hi else lo
            if unwind and abs(u_pre[i]) <= lim[i]:
                V[0, i] -= V[8, i]
                V[0, n + i] -= V[8, n + i]
            hit = True
    return hit


# ---------------------------------------------------------------------------- reaction
# R is (5, n) with rows 0 τ_s, 1 |k_s|, 2 δ, 3 k, 4 the effort limits the bounds rise to during a return.
# Label codes: 0 none, 1 ball pushing, 2 rope pulling.

@njit(cache=True)
def react_step(tau, v, side, flags, q_meas, R, v_zero, delta_t, yielding, out, codes):
    """Table I on every joint (label codes, kept where flagged) and, if ``yielding``, eqs. (38)–(39).

    out rows receive q̃_d = q + Δt q̃̇_d, q̃̇_d and q̃̈_d = 0, with
    q̃̇_d,i = l_s,i q̂̇_i e^{min(k_s,i(|τ̂_i| − τ_s,i), 5)} on flagged joints that move
    (|q̂̇_i| > v_zero, Remark 1) and 0 elsewhere, at most the joint's velocity limit R[5, i] in size (not in the
    paper); l_s,i = sgn τ̂_i sgn q̂̇_i, k_s,i = l_s,i |k_s,i|.
    """
    for i in range(tau.shape[0]):
        st, sv, sp = _sign(tau[i]), _sign(v[i]), _sign(side[i])
        codes[i] = 0 if (not flags[i] or sp == 0 or st == 0) else (1 if sp == st else 2)
        if yielding:
            vr = 0.0
            if flags[i] and abs(v[i]) > v_zero:
                l_s = st * sv
                vr = l_s * v[i] * math.exp(min(l_s * R[1, i] * (abs(tau[i]) - R[0, i]), 5.0))
                vr = min(max(vr, -R[5, i]), R[5, i])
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
def return_step(q_d, v_d, a_d, D, s, T, out, rows):
    """``hermite_step`` from (dq, dv) = the rows of D into out, and the same rows copied into ``rows`` (the fused
    period's reference, C rows 12–14)."""
    hermite_step(q_d, v_d, a_d, D[0], D[1], s, T, out)
    for k in range(3):
        for i in range(q_d.shape[0]):
            rows[k, i] = out[k, i]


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


# ---------------------------------------------------------------------------- safety reactions
# S is (7, n) with rows 0 q₀ (the pose at the flag), 1 q̇₀ (the velocity there), 2 the retract direction d (unit),
# 3 the admittance offset Δ, 4 Δ̇, 5 1/M, 6 D; P = (T, distance, top speed, acceleration, t_a, t_c) of the stop
# (T: its duration) and the retract's trapezoid (t_a: acceleration time, t_c: cruise time).

@njit(cache=True)
def safety_reference(S, P, t, out):
    """out rows = (q, q̇, q̈) of the reference at t after the flag: the controlled stop q₀ + q̇₀(t − t²/2T) (held at
    q₀ + q̇₀T/2 after T), plus d s(t) with the retract's trapezoid s (distance P[1]), plus the admittance offset Δ;
    with P[6] > 0 (drives that limit the torque rate) the stop and the retract are smooth (no step in q̈)."""
    T, dist, vtop, acc, ta, tc = P[0], P[1], P[2], P[3], P[4], P[5]
    if t < T and P[6] > 0.0:       # the smooth stop: q̇ = q̇₀(1 − 3x² + 2x³), x = t/T (no step in q̈)
        x = t / T
        f, fd, fdd = T * (x - x ** 3 + 0.5 * x ** 4), 1.0 - 3 * x * x + 2 * x ** 3, (6 * x * x - 6 * x) / T
    elif t < T:
        f, fd, fdd = t - t * t / (2 * T), 1.0 - t / T, -1.0 / T
    else:
        f, fd, fdd = 0.5 * T, 0.0, 0.0
    s, sd, sdd = 0.0, 0.0, 0.0
    if dist > 0.0 and P[6] > 0.0:  # the smooth retract over T_r = 2 ta: dist (10x³ − 15x⁴ + 6x⁵)
        x, Tr = min(t / (2 * ta), 1.0), 2 * ta
        s = dist * (10 * x ** 3 - 15 * x ** 4 + 6 * x ** 5)
        sd = dist * (30 * x * x - 60 * x ** 3 + 30 * x ** 4) / Tr
        sdd = dist * (60 * x - 180 * x * x + 120 * x ** 3) / (Tr * Tr)
    elif dist > 0.0:
        if t < ta:
            s, sd, sdd = 0.5 * acc * t * t, acc * t, acc
        elif t < ta + tc:
            s, sd = 0.5 * acc * ta * ta + vtop * (t - ta), vtop
        elif t < 2 * ta + tc:
            r = 2 * ta + tc - t
            s, sd, sdd = dist - 0.5 * acc * r * r, acc * r, -acc
        else:
            s = dist
    for i in range(S.shape[1]):
        out[0, i] = S[0, i] + S[1, i] * f + S[2, i] * s + S[3, i]
        out[1, i] = S[1, i] * fd + S[2, i] * sd + S[4, i]
        out[2, i] = S[1, i] * fdd + S[2, i] * sdd


@njit(cache=True)
def admittance_step(tau, S, dt, tau_s, vmax, amax):
    """One period of M Δ̈ + D Δ̇ = τ_e, τ_e,i = sgn τ_i max(|τ_i| − τ_s,i, 0) (what stands above the threshold),
    by semi-implicit Euler (Δ̇ first, its change held to ±amax_i dt and its value to ±vmax_i, then Δ with the new
    Δ̇); returns max |Δ̇|."""
    top = 0.0
    for i in range(tau.shape[0]):
        e = max(abs(tau[i]) - tau_s[i], 0.0)
        e = e if tau[i] > 0 else -e
        step = dt * S[5, i] * (e - S[6, i] * S[4, i])
        w = S[4, i] + min(max(step, -amax[i] * dt), amax[i] * dt)
        S[4, i] = min(max(w, -vmax[i]), vmax[i])
        S[3, i] += dt * S[4, i]
        top = max(top, abs(S[4, i]))
    return top


@_numba.once
def warm_up() -> None:
    """Compile the control kernels (or load them from numba's cache) for the argument types of the loop.

    The estimate and the quiet flags reach some kernels as read-only views.
    """
    _numba.warm_up()
    n = 1
    z = np.zeros(n)
    ro = np.zeros(n)
    ro.flags.writeable = False
    fl, fl_ro = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
    fl_ro.flags.writeable = False
    for v in (z, ro):
        smc_step(z, z, z, v, v, z, np.zeros((C_P + 6 * n, 2 * n)))
        react_step(v, v, z, fl, z, np.ones((6, n)), 0.0, 0.0, True, np.zeros((3, n)), np.zeros(n, dtype=np.int8))
    for flags in (fl, fl_ro):
        bound_step(z, ro, flags, z, np.ones((6, n)), 0, -1.0, z.copy(), z.copy())
        bound_step(z, z, flags, z, np.ones((6, n)), 0, -1.0, z.copy(), z.copy())
    vectors_ok(z, z, z, z, n)
    Vo, Xo, Io, Co = np.ones((20, n)), np.zeros((7, 7)), np.zeros((3, n), dtype=np.int64), np.zeros((C_P + 6, 2))
    Xo[3, :7] = 1.0
    cycle_begin(z, z, z, z, z, Vo, Xo, Io, Co)
    Vc = np.zeros((C_P + 6 * n, 2 * n))
    saturate_step(z, np.ones(n), Vc, z.copy())
    saturate_step(Vc[C_U, :n], np.ones(n), Vc, z.copy())
    for v in (z, ro):
        rate_step(v, np.ones(n), z, np.ones(n), Vc, True, z.copy())
        rate_step(Vc[C_U, :n], np.ones(n), z, np.ones(n), Vc, True, z.copy())
    for v in (z, ro):
        smc_finish(z, Vc, v)
        smc_finish_saturate(z, Vc, v, np.ones(n), z.copy())
    hermite_step(z, z, z, z, z, 0.5, 1.0, np.zeros((3, n)))
    for rows in (np.zeros((3, n)), Vc[C_REF:C_REF + 3, :n]):   # a scratch, or the fused period's reference
        return_step(z, z, z, np.zeros((2, n)), 0.5, 1.0, np.zeros((3, n)), rows)
    S = np.ones((7, n))
    safety_reference(S, np.ones(7), 0.5, np.zeros((3, n)))
    for v in (z, ro):
        admittance_step(v, S, 1e-3, z, z, z)
