"""Compiled (numba) inner loops of the disturbance flag (:mod:`nsmo.detect.flag`).

The maths is documented in :mod:`nsmo.detect.flag`; these functions only evaluate it, in place, on
preallocated buffers: F is (7, n) with rows 0 τ_s (this sample's, for dynamic thresholds), 1 release
levels, 2 the band's centre b, 3–4 the states of its lag, 5 the change detector's baseline β (NaN until the first
sample: a lag of |τ̂ − b|), 6 the gain it compares, |τ̂ − b| − β (≥ 0; −1 while disarmed); C rows 0 τ_0, 1 c_v, 2 c_a, 3 c_u, 4 the ceiling (inf: none), 5 b_0, 6 b_c, 7 b_v, 8 1/v_b, 9 the speed
b_v's term stops growing at (inf: none), 10 the factor α = 1 − e^{−dt/T_b} of each of the centre's three first-order
lags (1: no lag), 11 the change threshold τ_c (inf: no change detector), 12 the baseline's factor
α_β = 1 − e^{−dt/T_β}, 13 and 14 the speed and the reference acceleration below which a joint rests (the change detector arms on an
arm at rest); I rows
0 samples above a threshold, 1 samples flagged, 2 samples the baseline has stood frozen, 3 (column 0) samples the
arm has rested, 4 and 5 (every column) the debounce and the hold in samples.
"""

from __future__ import annotations

import numpy as np

from .. import _numba
from .._numba import njit


@njit(cache=True)
def moving_threshold(F, C, v, a, u, keep):
    """Dynamic thresholds in place: F[0] = min(C[0] + C[1]|v| + C[2]|a| + C[3]|u|, C[4]), the release
    level F[1] = keep · F[0] (keep = 1 − hysteresis) and the centre F[2]: C[5] + C[6] tanh(v C[8])
    + C[7] sat(v, C[9]) through three first-order lags in a row, x += C[10] (input − x) each (as τ̂_d
    lags what it reads: the recommended observer's response is a triple pole)."""
    for i in range(F.shape[1]):
        F[0, i] = min(C[0, i] + C[1, i] * abs(v[i]) + C[2, i] * abs(a[i]) + C[3, i] * abs(u[i]), C[4, i])
        F[1, i] = keep * F[0, i]
        b = C[5, i] + C[6, i] * np.tanh(v[i] * C[8, i]) + C[7, i] * min(max(v[i], -C[9, i]), C[9, i])
        F[3, i] = F[3, i] + C[10, i] * (b - F[3, i])
        F[4, i] = F[4, i] + C[10, i] * (F[3, i] - F[4, i])
        F[2, i] = F[2, i] + C[10, i] * (F[4, i] - F[2, i])


@njit(cache=True, inline="always")
def band_step(tau_hat, F, flags, I):
    """Fig. 5's flag with debounce, hysteresis and hold alone, in place, on |τ̂_i − b_i| (b = F[2]); returns whether
    any flag is up (the loop's path while no change detector is asked for)."""
    on_steps, hold_steps = I[4, 0], I[5, 0]
    anyf = False
    for i in range(tau_hat.shape[0]):
        mag = abs(tau_hat[i] - F[2, i])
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
def flag_step(tau_hat, v, a, F, C, flags, I, keep, freeze_steps, arm_steps):
    """Fig. 5's flag with debounce, hysteresis and hold, in place, on |τ̂_i − b_i| (b = F[2], 0 but for a
    centred dynamic threshold), or'd with the change detector: |τ̂_i − b_i| − β_i > τ_c,i, what the disturbance's
    magnitude gained on its baseline β_i (a push adds to the torque a held arm bears; a slip its own controller
    causes lets that go, and the magnitude falls). The change detector is armed once the arm has rested
    ``arm_steps`` samples (every |q̂̇_j| below C[13, j] and every |q̈_d,j| below C[14, j]: the reference holds too);
    until then β_i is |τ̂_i − b_i| itself, and armed it is a first-order lag of it (factor C[12]) that follows slow
    changes while the joint is not flagged, stands frozen while it is, for at most ``freeze_steps`` samples (then
    follows again, so that an offset a push left is learned). F[5] is β, F[6] the gain compared (floored at 0; −1
    while disarmed). ``arm_steps`` < 0: no change detector (Fig. 5's flag alone, :func:`band_step`). Returns whether
    any flag is up."""
    if arm_steps < 0:
        return band_step(tau_hat, F, flags, I)
    on_steps, hold_steps = I[4, 0], I[5, 0]
    n = tau_hat.shape[0]
    rest = True
    for i in range(n):
        if not (abs(v[i]) < C[13, i] and abs(a[i]) < C[14, i]):
            rest = False
    I[3, 0] = I[3, 0] + 1 if rest else 0
    armed = I[3, 0] >= arm_steps
    anyf = False
    for i in range(n):
        mag = abs(tau_hat[i] - F[2, i])
        watching = armed or flags[i]
        if F[5, i] != F[5, i] or not watching:
            F[5, i] = mag
        dev = mag - F[5, i]                 # what |τ̂ − b| gained on its baseline
        F[6, i] = (dev if dev > 0.0 else 0.0) if watching else -1.0
        I[0, i] = I[0, i] + 1 if (mag > F[0, i] or F[6, i] > C[11, i]) else 0
        if flags[i]:
            I[1, i] += 1
            if mag < F[1, i] and F[6, i] < keep * C[11, i] and I[1, i] >= hold_steps:
                flags[i] = False
        else:
            I[1, i] = 0
            if I[0, i] > on_steps:
                flags[i] = True
        if flags[i] and I[2, i] < freeze_steps:
            I[2, i] += 1
        else:
            if not flags[i]:
                I[2, i] = 0
            F[5, i] = F[5, i] + C[12, i] * (mag - F[5, i])
        anyf = anyf or flags[i]
    return anyf


@njit(cache=True)
def flag_series(tau_hat, v, a, u, F, C, flags, I, keep, freeze_steps, arm_steps, dynamic, out_flags, out_thr,
                out_ctr, out_dev):
    """The flag over a whole record (m, n), as :func:`flag_step` (and :func:`moving_threshold` when ``dynamic``)
    one sample after another; rows k of ``out_flags``, ``out_thr``, ``out_ctr`` and ``out_dev`` receive the flags,
    the threshold, the centre and the change detector's deviation of sample k. The loop both the offline estimate
    and calibration run (:func:`nsmo.detect.flag.flag_record`)."""
    for k in range(tau_hat.shape[0]):
        if dynamic:
            moving_threshold(F, C, v[k], a[k], u[k], keep)
        flag_step(tau_hat[k], v[k], a[k], F, C, flags, I, keep, freeze_steps, arm_steps)
        for i in range(tau_hat.shape[1]):
            out_flags[k, i] = flags[i]
            out_thr[k, i] = F[0, i]
            out_ctr[k, i] = F[2, i]
            out_dev[k, i] = F[6, i]


@_numba.once
def warm_up() -> None:
    """Compile the flag kernels (or load them from numba's cache) for the argument types of the loop
    (the estimate reaches them as read-only views)."""
    _numba.warm_up()
    n = 1
    z = np.zeros(n)
    ro = np.zeros(n)
    ro.flags.writeable = False
    fl = np.zeros(n, dtype=np.bool_)
    for v in (z, ro):
        band_step(v, np.ones((7, n)), fl.copy(), np.zeros((6, n), dtype=np.int64))
        for w in (z, ro):
            for arm in (0, -1):
                flag_step(v, w, w, np.ones((7, n)), np.ones((15, n)), fl.copy(), np.zeros((6, n), dtype=np.int64), 0.8,
                          0, arm)
        moving_threshold(np.ones((7, n)), np.ones((15, n)), v, z, z, 0.8)
        moving_threshold(np.ones((7, n)), np.ones((15, n)), v, v, v, 0.8)


@njit(cache=True)
def contact_costs(R, J, pj, r, nrm, sgn, w, z, cost, mag):
    r"""One sample of the single-contact fit (:mod:`nsmo.detect.isolation`), in place, for every candidate point i.

    Point i sits on the link of joint pj[i], at r[i] with outward normal nrm[i] in that joint's frame; R (n, 3, 3) and
    J (n, 6, n) are the joints' rotations and Jacobians (at their origins, world-aligned axes). A unit force
    g = sgn R n_i there (sgn −1: a push into the surface, +1: a pull) gives the weighted joint torque
    ã = w ∘ (J_vᵀ g + J_ωᵀ (ρ × g)), ρ = R r_i (that is, w ∘ J_pᵀ g); the magnitude f = max(ã·z, 0)/‖ã‖² fits
    z = w ∘ τ̂_d best, mag[i] = f, and cost[i] += ‖z − f ã‖².
    """
    n = z.shape[0]
    zz = 0.0
    for c in range(n):
        zz += z[c] * z[c]
    for i in range(pj.shape[0]):
        j = pj[i]
        g0 = sgn * (R[j, 0, 0] * nrm[i, 0] + R[j, 0, 1] * nrm[i, 1] + R[j, 0, 2] * nrm[i, 2])
        g1 = sgn * (R[j, 1, 0] * nrm[i, 0] + R[j, 1, 1] * nrm[i, 1] + R[j, 1, 2] * nrm[i, 2])
        g2 = sgn * (R[j, 2, 0] * nrm[i, 0] + R[j, 2, 1] * nrm[i, 1] + R[j, 2, 2] * nrm[i, 2])
        p0 = R[j, 0, 0] * r[i, 0] + R[j, 0, 1] * r[i, 1] + R[j, 0, 2] * r[i, 2]
        p1 = R[j, 1, 0] * r[i, 0] + R[j, 1, 1] * r[i, 1] + R[j, 1, 2] * r[i, 2]
        p2 = R[j, 2, 0] * r[i, 0] + R[j, 2, 1] * r[i, 1] + R[j, 2, 2] * r[i, 2]
        m0, m1, m2 = p1 * g2 - p2 * g1, p2 * g0 - p0 * g2, p0 * g1 - p1 * g0
        dot = 0.0
        aa = 0.0
        for c in range(n):
            a = w[c] * (J[j, 0, c] * g0 + J[j, 1, c] * g1 + J[j, 2, c] * g2
                        + J[j, 3, c] * m0 + J[j, 4, c] * m1 + J[j, 5, c] * m2)
            dot += a * z[c]
            aa += a * a
        f = dot / aa if dot > 0.0 and aa > 1e-300 else 0.0
        cost[i] += zz - f * dot
        mag[i] = f
