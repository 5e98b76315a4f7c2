"""Compiled (numba) inner loops of the control cycle.

Each kernel does, in one call, the small-vector arithmetic of one step that NumPy would
spread over a dozen calls of 0.3–1 µs each. The maths is documented where it is used
(:mod:`nsmo.observer`, :mod:`nsmo.controller`, :mod:`nsmo.protection`); these functions
only evaluate it. They write into preallocated output arrays and allocate nothing.
Switching functions are selected by code: 0 sign, 1 sat, 2 tanh (:func:`nsmo.switching.switching_code`).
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
def all_finite(a, b):
    """True if every entry of the vectors a and b is finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    for i in range(b.shape[0]):
        if not math.isfinite(b[i]):
            return False
    return True


@njit(cache=True)
def smo_prepare(x, u, n, v_guard, u_guard, viscous, coulomb, inv_cv, vh, tau):
    """Guarded velocity estimate vh and the torque argument of g: tau = clip(u) − F(vh)."""
    for i in range(n):
        v = min(max(x[n + i], -v_guard[i]), v_guard[i])
        vh[i] = v
        f = viscous[i] * v
        if coulomb[i] != 0.0:
            f += coulomb[i] * math.tanh(v * inv_cv)
        tau[i] = min(max(u[i], -u_guard[i]), u_guard[i]) - f


@njit(cache=True)
def smo_update(x, y0, y, k, sub, g, W, H, rho, kind, inv_eps, g_guard, n, w, s, x_out):
    """Sub-step k of ``sub`` of the observer: x_out = W [x; ya; dy; clip(g); u_s], exactly discretized.

    The measurement is interpolated, ya = y0 + k dy with dy = (y − y0)/sub (first-order hold);
    u_s = −rho σ(H (q̂ − ya)/ε) (eqs. 14–15); s receives H (q̂ − ya).
    """
    m = 3 * n
    for i in range(m):
        w[i] = x[i]
    for i in range(n):
        dyi = (y[i] - y0[i]) / sub
        w[m + i] = y0[i] + k * dyi
        w[m + n + i] = dyi
        w[m + 2 * n + i] = min(max(g[i], -g_guard), g_guard)
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += H[i, j] * (x[j] - w[m + j])
        s[i] = acc
        w[m + 3 * n + i] = -rho[i] * _sigma(kind, acc * inv_eps)
    for i in range(m):
        acc = 0.0
        for j in range(w.shape[0]):
            acc += W[i, j] * w[j]
        x_out[i] = acc


@njit(cache=True)
def smo_output(x, M, n, q, v, f, tau):
    """Split the state and compute τ̂_d = M f̂_d (eq. 18), M given by its upper triangle (as CRBA fills it)."""
    for i in range(n):
        q[i] = x[i]
        v[i] = x[n + i]
        f[i] = x[2 * n + i]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += (M[i, j] if i <= j else M[j, i]) * x[2 * n + j]
        tau[i] = acc


@njit(cache=True)
def smc_step(xd, xdd, qh, vh, y, G, AKdt, K_low, L1_low, rho, kind, inv_eps, viscous, coulomb, inv_cv,
             integral, s, a, fric, sig):
    """Eqs. (23)–(30) on the estimate: ŝ, the integral of (A + K)ς, a = B⁺Û_κ and F(q̂̇) (sig: workspace)."""
    n = qh.shape[0]
    m = 2 * n
    for i in range(n):
        sig[i] = xd[i] - qh[i]
        sig[n + i] = xd[n + i] - vh[i]
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += G[i, j] * (sig[j] - integral[j])
        s[i] = acc
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += AKdt[i, j] * sig[j]
        integral[i] += acc
    for i in range(n):
        acc = xdd[n + i] + rho[i] * _sigma(kind, s[n + i] * inv_eps)
        for j in range(m):
            acc -= K_low[i, j] * sig[j]
        for j in range(n):
            acc -= L1_low[i, j] * (y[j] - qh[j])
        a[i] = acc
        f = viscous[i] * vh[i]
        if coulomb[i] != 0.0:
            f += coulomb[i] * math.tanh(vh[i] * inv_cv)
        fric[i] = f


@njit(cache=True)
def flag_step(tau_hat, tau_s, release, flags, above, age, on_steps, hold_steps):
    """Fig. 5's flag with debounce, hysteresis and hold, in place; returns whether any flag is up."""
    anyf = False
    for i in range(tau_hat.shape[0]):
        mag = abs(tau_hat[i])
        above[i] = above[i] + 1 if mag > tau_s[i] else 0
        if flags[i]:
            age[i] += 1
            if mag < release[i] and age[i] >= hold_steps:
                flags[i] = False
        else:
            age[i] = 0
            if above[i] > on_steps:
                flags[i] = True
        anyf = anyf or flags[i]
    return anyf


@njit(cache=True)
def quantize(q, step, out):
    """Encoder reading: q rounded to a multiple of step (round half to even, as numpy.round)."""
    for i in range(q.shape[0]):
        out[i] = np.round(q[i] / step) * step


@njit(cache=True)
def rk4_stage(q, v, kq, ka, c, q_out, v_out):
    """RK4 stage state: q_out = q + c kq, v_out = v + c ka."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + c * kq[i]
        v_out[i] = v[i] + c * ka[i]


@njit(cache=True)
def rk4_combine(x, k1, k2, k3, k4, h6):
    """x += h/6 (k1 + 2 k2 + 2 k3 + k4), in place."""
    for i in range(x.shape[0]):
        x[i] += h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def friction_state(v, dt, stick_velocity, stick_time, static, coulomb, rest, level):
    """Plant friction level: static after resting stick_time below stick_velocity, Coulomb otherwise."""
    for i in range(v.shape[0]):
        rest[i] = rest[i] + dt if abs(v[i]) < stick_velocity else 0.0
        level[i] = max(static[i], coulomb[i]) if rest[i] >= stick_time else coulomb[i]


def warm_up() -> None:
    """Compile every kernel (or load it from numba's cache) so the first control step is not slow."""
    n = 1
    z, zz, m3 = np.zeros(n), np.zeros((n, n)), np.zeros(3 * n)
    all_finite(z, z)
    smo_prepare(m3, z, n, z + 1, z + 1, z, z, 1.0, z.copy(), z.copy())
    smo_update(m3, z, z, 0, 1, z, np.zeros((3 * n, 7 * n)), zz, z, 1, 1.0, 1.0, n, np.zeros(7 * n), z.copy(), m3.copy())
    smo_output(m3, zz, n, z.copy(), z.copy(), z.copy(), z.copy())
    smc_step(np.zeros(2), np.zeros(2), z, z, z, np.eye(2), np.zeros((2, 2)), np.zeros((1, 2)), zz, z, 1, 1.0,
             z, z, 1.0, np.zeros(2), np.zeros(2), z.copy(), z.copy(), np.zeros(2))
    flag_step(z, z + 1, z + 1, np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.int64),
              np.zeros(n, dtype=np.int64), 0, 0)
    quantize(z, 1.0, z.copy())
    friction_state(z, 1.0, 1.0, 1.0, z, z, z.copy(), z.copy())
    rk4_stage(z, z, z, z, 1.0, z.copy(), z.copy())
    rk4_combine(z.copy(), z, z, z, z, 1.0)
