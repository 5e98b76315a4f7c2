"""Compiled (numba) inner loops of the simulated plant and its environment.

The maths is documented where it is used (:mod:`nsmo.sim.plant`,
:mod:`nsmo.sim.environment`); these functions only evaluate it, writing into
preallocated buffers whose layouts are given below.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _numba
from .._numba import njit

# ---------------------------------------------------------------------------- environment
# A frame's rotation R, origin p and 6 x n Jacobian J6 (LOCAL_WORLD_ALIGNED, from Pinocchio) give
# a point's position, velocity and 3 x n Jacobian.

@njit(cache=True)
def take(a, b):
    """Whether the vector a differs from b anywhere (b is then overwritten with a)."""
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            b[:] = a
            return True
    return False


@njit(cache=True)
def frame_jacobian(J, p, cols, J6):
    """A frame's 6 x n Jacobian in LOCAL_WORLD_ALIGNED axes from the joints' world Jacobian J (Pinocchio's
    ``data.J`` after ``computeJointJacobians``) and the frame's origin p: on the columns ``cols`` (the joints that
    support the frame), J6 = [J_lin − p × J_ang; J_ang], as Pinocchio's ``getFrameJacobian`` computes it (the same
    operations, so bit for bit the same); zero elsewhere."""
    J6[:] = 0.0
    for j in cols:
        wx, wy, wz = J[3, j], J[4, j], J[5, j]
        J6[0, j] = J[0, j] - (p[1] * wz - p[2] * wy)
        J6[1, j] = J[1, j] - (p[2] * wx - p[0] * wz)
        J6[2, j] = J[2, j] - (p[0] * wy - p[1] * wx)
        J6[3, j], J6[4, j], J6[5, j] = wx, wy, wz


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
def rope_force(R, p, J6, offset, v, anchor, pull, pull_dir, length, stiffness, damping, tau):
    """A rope from the point to the anchor moved by ``pull`` along ``pull_dir`` (a + pull d): tension
    max(k (ℓ − ℓ₀) − c ṗ·û, 0) and tau += Jᵀ(tension û); returns the tension, or −1 (tau untouched) while the rope is
    slack."""
    n = J6.shape[1]
    P, pdot, J = np.empty(3), np.empty(3), np.empty((3, n))
    point_jacobian(R, p, J6, offset, v, P, pdot, J)
    d = np.empty(3)
    for k in range(3):
        d[k] = (anchor[k] + pull * pull_dir[k]) - P[k]
    ell = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    if ell <= length or ell == 0.0:
        return -1.0
    u = d / ell
    tension = max(stiffness * (ell - length) - damping * (pdot[0] * u[0] + pdot[1] * u[1] + pdot[2] * u[2]), 0.0)
    for j in range(n):
        tau[j] += tension * (J[0, j] * u[0] + J[1, j] * u[1] + J[2, j] * u[2])
    return tension


@njit(cache=True)
def wall_force(R, p, J6, offset, v, plane, normal, stiffness, damping, tau):
    """A wall through ``plane`` with outward ``normal`` (unit): penetration δ = (plane − P)·n̂ of the point P,
    F = max(k δ + c δ̇, 0) and tau += Jᵀ(F n̂); returns F, or −1 (tau untouched) while the point is clear of it."""
    n = J6.shape[1]
    P, pdot, J = np.empty(3), np.empty(3), np.empty((3, n))
    point_jacobian(R, p, J6, offset, v, P, pdot, J)
    pen = (plane[0] - P[0]) * normal[0] + (plane[1] - P[1]) * normal[1] + (plane[2] - P[2]) * normal[2]
    if pen <= 0.0:
        return -1.0
    rate = -(pdot[0] * normal[0] + pdot[1] * normal[1] + pdot[2] * normal[2])
    F = max(stiffness * pen + damping * rate, 0.0)
    for j in range(n):
        tau[j] += F * (J[0, j] * normal[0] + J[1, j] * normal[1] + J[2, j] * normal[2])
    return F


@njit(cache=True)
def ball_contact(R, p, J6, seg_a, seg_b, z, v, reach, stiffness, damping, mass, tau, zdot):
    """Hunt–Crossley contact of a ball z = [c, ċ] with the link capsule from seg_a to seg_b (frame points).

    F = max(k δ^1.5 (1 + α δ̇), 0) with δ = reach − (distance from c to the segment); tau += Jᵀ(−F n̂)
    at the nearest segment point, and the ball's ż = [ċ, F n̂ / mass] in zdot (c̈ = 0 without contact). Returns F,
    or −1 (tau untouched) without contact.
    """
    n = J6.shape[1]
    for k in range(3):
        zdot[k] = z[3 + k]
        zdot[3 + k] = 0.0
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
        tau[j] += -F * (J[0, j] * nrm[0] + J[1, j] * nrm[1] + J[2, j] * nrm[2])
    for k in range(3):
        zdot[3 + k] = F * nrm[k] / mass
    return F


# For Strategy 2's φ_p (Environment.obstacle_side): each obstacle's point P on the arm, the obstacle's point obs, the
# point's Jacobian J (3 x n) and the gap between them (the nearest obstacle is the one with the smallest gap).

@njit(cache=True)
def rope_side(R, p, J6, offset, anchor, pull, pull_dir, length, P, obs, J):
    """A held rope: P its tie point, obs its anchor a + pull d; returns ℓ₀ − |obs − P| (negative while stretched)."""
    pdot, zero = np.empty(3), np.zeros(J6.shape[1])
    point_jacobian(R, p, J6, offset, zero, P, pdot, J)
    for k in range(3):
        obs[k] = anchor[k] + pull * pull_dir[k]
    return length - math.sqrt((obs[0] - P[0]) ** 2 + (obs[1] - P[1]) ** 2 + (obs[2] - P[2]) ** 2)


@njit(cache=True, inline="always")
def capsule_nearest(R, p, seg_a, seg_b, c, near):
    """The axis point near of the link capsule from seg_a to seg_b (frame points) nearest to c; returns |c − near|."""
    a, b, ab = np.empty(3), np.empty(3), np.empty(3)
    for k in range(3):
        a[k] = R[k, 0] * seg_a[0] + R[k, 1] * seg_a[1] + R[k, 2] * seg_a[2] + p[k]
        b[k] = R[k, 0] * seg_b[0] + R[k, 1] * seg_b[1] + R[k, 2] * seg_b[2] + p[k]
        ab[k] = b[k] - a[k]
    s = (((c[0] - a[0]) * ab[0] + (c[1] - a[1]) * ab[1] + (c[2] - a[2]) * ab[2])
         / max(ab[0] ** 2 + ab[1] ** 2 + ab[2] ** 2, 1e-12))
    s = min(max(s, 0.0), 1.0)
    for k in range(3):
        near[k] = a[k] + s * ab[k]
    return math.sqrt((near[0] - c[0]) ** 2 + (near[1] - c[1]) ** 2 + (near[2] - c[2]) ** 2)


@njit(cache=True)
def ball_side(R, p, J6, seg_a, seg_b, c, reach, P, obs, J):
    """A flying ball at c: P the link capsule's axis point nearest to it, obs = c; returns the gap between the ball's
    surface and the capsule's (|c − P| − reach)."""
    near, offset = np.empty(3), np.empty(3)
    dist = capsule_nearest(R, p, seg_a, seg_b, c, near)
    for k in range(3):
        obs[k] = c[k]
        offset[k] = R[0, k] * (near[0] - p[0]) + R[1, k] * (near[1] - p[1]) + R[2, k] * (near[2] - p[2])
    pdot, zero = np.empty(3), np.zeros(J6.shape[1])
    point_jacobian(R, p, J6, offset, zero, P, pdot, J)
    return dist - reach


@njit(cache=True)
def wall_side(R, p, J6, offset, plane, normal, P, obs, J):
    """A wall: P the link point that meets it, obs the wall's point across from it; returns P's distance to it."""
    pdot, zero = np.empty(3), np.zeros(J6.shape[1])
    point_jacobian(R, p, J6, offset, zero, P, pdot, J)
    gap = (P[0] - plane[0]) * normal[0] + (P[1] - plane[1]) * normal[1] + (P[2] - plane[2]) * normal[2]
    for k in range(3):
        obs[k] = P[k] - gap * normal[k]
    return gap


@njit(cache=True)
def ball_near(R, p, seg_a, seg_b, c, link_radius, near, point):
    """A ball at c and the link capsule from seg_a to seg_b (frame points) of radius link_radius: near, the axis point
    nearest to c, and point, the capsule's surface point towards c; returns |c − near|."""
    dist = capsule_nearest(R, p, seg_a, seg_b, c, near)
    for k in range(3):
        point[k] = near[k] - link_radius * (near[k] - c[k]) / max(dist, 1e-12)
    return dist


@njit(cache=True)
def scaled_unit(d, f, out):
    """out = f d / max(|d|, 1e-12): a force of size f along d."""
    nrm = max(math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2), 1e-12)
    for k in range(3):
        out[k] = f * d[k] / nrm


@njit(cache=True)
def obstacle_phi(P, obs, J, out):
    """φ_p,i = (P − obs)·J_i/‖J_i‖ per joint (0 where ‖J_i‖ ≤ 1e-9: the joint does not move the point)."""
    for j in range(J.shape[1]):
        nrm = math.sqrt(J[0, j] ** 2 + J[1, j] ** 2 + J[2, j] ** 2)
        proj = (P[0] - obs[0]) * J[0, j] + (P[1] - obs[1]) * J[1, j] + (P[2] - obs[2]) * J[2, j]
        out[j] = proj / max(nrm, 1e-12) if nrm > 1e-9 else 0.0


@njit(cache=True)
def friction_state(v, S, C):
    """Plant friction level S[3]: static S[0] after resting C[2] s (time at rest S[2]) below C[1] rad/s,
    Coulomb S[1] otherwise; C[0] = dt."""
    for i in range(v.shape[0]):
        S[2, i] = S[2, i] + C[0] if abs(v[i]) < C[1] else 0.0
        S[3, i] = max(S[0, i], S[1, i]) if S[2, i] >= C[2] else S[1, i]


# ---------------------------------------------------------------------------- plant

@njit(cache=True)
def add_into(a, b):
    """a += b (a stage's torque plus the events')."""
    for i in range(a.shape[0]):
        a[i] = a[i] + b[i]


@njit(cache=True)
def rk4_point(z, zdot, c, out):
    """An RK4 stage's state, out = z + c ż (the balls' state, with numpy's order of operations)."""
    for i in range(z.shape[0]):
        out[i] = z[i] + c * zdot[i]


@njit(cache=True)
def rk4_combine(z, Zd, w, out):
    """RK4's step, out = z + w (ż₁ + 2 ż₂ + 2 ż₃ + ż₄) with w = h/6 and the stages' ż the rows of Zd (numpy's order of
    operations)."""
    for i in range(z.shape[0]):
        out[i] = z[i] + w * (((Zd[0, i] + 2.0 * Zd[1, i]) + 2.0 * Zd[2, i]) + Zd[3, i])


@njit(cache=True)
def quantize(q, step, out):
    """Encoder reading: q rounded to a multiple of step (round half to even, as numpy.round)."""
    for i in range(q.shape[0]):
        out[i] = np.round(q[i] / step) * step


@njit(cache=True)
def log_period(L, k, y, q_hat, v_hat, tau_hat, u, u_ctrl, state, flags, F):
    """Row k of a run's log in one call: L[k] rows 0 y, 1 q̂, 2 q̂̇, 3 τ̂_d, 4 u, 5 u_ctrl, 6 and 7 the plant's
    (q, q̇) (``state``'s rows), F[k] the flags."""
    for i in range(y.shape[0]):
        L[k, 0, i], L[k, 1, i], L[k, 2, i], L[k, 3, i] = y[i], q_hat[i], v_hat[i], tau_hat[i]
        L[k, 4, i], L[k, 5, i], L[k, 6, i], L[k, 7, i] = u[i], u_ctrl[i], state[0, i], state[1, i]
        F[k, i] = flags[i]


@njit(cache=True)
def log_reference(Q, V, U, k, q_d, v_d, bound, bounding):
    """Row k of a run's commanded reference (Q, V) while it is not the nominal one, and of the bounds U if they act."""
    for i in range(q_d.shape[0]):
        Q[k, i], V[k, i] = q_d[i], v_d[i]
        if bounding:
            U[k, i] = bound[i]


@njit(cache=True)
def implausible(q, v, bounds):
    """The first joint whose state is not finite or beyond bounds (rows: q low, q high, |v| high), or −1."""
    for i in range(q.shape[0]):
        if not (math.isfinite(q[i]) and math.isfinite(v[i])):
            return i
        if q[i] < bounds[0, i] or q[i] > bounds[1, i] or abs(v[i]) > bounds[2, i]:
            return i
    return -1


@njit(cache=True)
def encoder_read(state, step, bounds, out):
    """A period's reading of the plant's state (q; q̇): ``implausible``'s code for it, and while it is plausible
    (−1) the encoder's reading of q in out: rounded to a multiple of step as ``quantize`` does, or exact (step 0)."""
    j = implausible(state[0], state[1], bounds)
    if j >= 0:
        return j
    for i in range(state.shape[1]):
        out[i] = np.round(state[0, i] / step) * step if step > 0 else state[0, i]
    return -1


@njit(cache=True)
def _plant_torque(B, C, first):
    """Stage torque B[4] = u + F_plant(vs) − F_model(vs) at the stage velocity vs = B[3] (C: h, 1/v_eps, then
    each joint's 1/v_c)."""
    inv_veps = C[1]
    for i in range(B.shape[1]):
        vs = B[3, i]
        fp = -(B[17, i] + B[19, i] * abs(B[5, i])) * math.tanh(vs * inv_veps) - B[18, i] * vs * abs(vs)
        fm = B[7, i] * vs
        if B[8, i] != 0.0:
            fm += B[8, i] * math.tanh(vs * C[2 + i])
        B[4, i] = B[5, i] + fp - fm
        if first:
            B[6, i] = fp


@njit(cache=True)
def plant_start(B, u, level, drag, load, C, out):
    """Start a control period of the plant's RK4 (see :func:`plant_stage`): u, the friction level, drag
    and load-dependent friction held over it, stage 0 at (q, v); out = the plant's friction beyond the model's at
    the period's start (B row 6)."""
    for i in range(B.shape[1]):
        B[5, i] = min(max(u[i], -B[20, i]), B[20, i])          # the drives saturate at their effort limits
        B[17, i] = level[i]
        B[18, i] = drag[i]
        B[19, i] = load[i]
        B[2, i] = B[0, i]
        B[3, i] = B[1, i]
    _plant_torque(B, C, True)
    for i in range(B.shape[1]):
        out[i] = B[6, i]


@njit(cache=True)
def plant_stage(B, j, a, C):
    """One stage of the plant's classical RK4 on the rows of B (see :class:`nsmo.sim.plant.Plant`).

    Rows: 0 q, 1 v (state), 2 qs, 3 vs (stage state), 4 tau (stage torque), 5 u, 6 the plant
    friction at the period's start, 7 model viscous, 8 model Coulomb, 9–12 the stage velocities,
    13–16 the stage accelerations, 17 the plant friction level, 18 its drag, 19 its load coefficient,
    20 the drives' torque limits (u is saturated there at the period's start); C = (h, 1/v_eps, then each joint's
    1/v_c).
    Takes the acceleration a of stage j = 0..3 and moves to stage j + 1 (after stage 3:
    q, v += h/6 (k1 + 2k2 + 2k3 + k4) and stage 0 of the next step). Then tau = u + F_plant(vs)
    − F_model(vs): the friction the plant has beyond the model (F_plant = −level tanh(vs / v_eps))
    minus the model's own F = F_v vs + F_c tanh(vs / v_c), which Pinocchio's ABA does not include
    (with drag and load-dependent friction, F_plant = −(level + load |u|) tanh(vs / v_eps) − drag · vs |vs|).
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


@njit(cache=True)
def brake_step(q, v, q_start, v_start, m, lock, brake, dt):
    """The brakes over one control period, after the free RK4 step from (q_start, v_start) to (q, v) (in place):
    a locked joint stays where it locked (v = 0) unless holding it took more than its brake torque (it then slips:
    unlocked); a free joint loses up to brake·dt/m_ii of its speed, and locks where that stops it."""
    for i in range(q.shape[0]):
        if lock[i] == lock[i]:                    # locked (NaN: free)
            if abs(v[i] - v_start[i]) * m[i] / dt <= brake[i]:
                q[i], v[i] = lock[i], 0.0
                continue
            lock[i] = math.nan
        dv = brake[i] * dt / m[i]
        if abs(v[i]) <= dv:
            v[i], lock[i] = 0.0, q[i]
        else:
            v[i] -= dv if v[i] > 0 else -dv


@njit(cache=True)
def stribeck_level(v, S, vs):
    """The sliding friction level S[3] at speed v (Stribeck): Coulomb S[1] plus the static excess
    max(S[0], S[1]) − S[1] times exp(−(v/vs)²)."""
    for i in range(v.shape[0]):
        excess = max(S[0, i], S[1, i]) - S[1, i]
        r = v[i] / vs
        S[3, i] = S[1, i] + excess * math.exp(-r * r)


@_numba.once
def warm_up() -> None:
    """Compile the plant's and the environment's kernels (or load them from numba's cache).

    The plant state reaches some as read-only views, and Pinocchio's rotations are Fortran-ordered.
    """
    _numba.warm_up()
    n = 1
    z, e3, j6 = np.zeros(n), np.zeros(3), np.zeros((6, n))
    ro = np.zeros(n)
    ro.flags.writeable = False
    Rf = np.asfortranarray(np.eye(3))
    ro2 = np.zeros((2, n))
    ro2.flags.writeable = False
    encoder_read(ro2, 1.0, np.ones((3, n)), z.copy())
    for v in (z, ro):
        implausible(v, v, np.ones((3, n)))
        take(v, z.copy())
        quantize(v, 1.0, z.copy())
        friction_state(v, np.zeros((4, n)), np.ones(3))
        point_jacobian(Rf, e3, j6, e3, v, e3.copy(), e3.copy(), np.zeros((3, n)))
    frame_jacobian(np.asfortranarray(j6), e3, np.zeros(1, np.int64), j6.copy())
    rope_force(Rf, e3, j6, e3, z, e3, 0.0, e3, 1.0, 1.0, 1.0, z.copy())
    rope_side(Rf, e3, j6, e3, e3, 0.0, e3, 1.0, e3.copy(), e3.copy(), np.zeros((3, n)))
    ball_side(Rf, e3, j6, e3, e3, e3, 1.0, e3.copy(), e3.copy(), np.zeros((3, n)))
    wall_side(Rf, e3, j6, e3, e3, e3, e3.copy(), e3.copy(), np.zeros((3, n)))
    obstacle_phi(e3, e3, np.zeros((3, n)), z.copy())
    ball_near(Rf, e3, e3, e3, e3, 1.0, e3.copy(), e3.copy())
    scaled_unit(e3, 1.0, e3.copy())
    wall_force(Rf, e3, j6, e3, z, e3, e3, 1.0, 1.0, z.copy())
    ball_contact(Rf, e3, j6, e3, e3, np.zeros(6), z, 1.0, 1.0, 1.0, 1.0, z.copy(), np.zeros(6))
    for u in (z, ro):
        plant_start(np.zeros((21, n)), u, z, z, z, np.ones(2 + n), z.copy())
    rk4_point(z, z, 1.0, z.copy())
    add_into(z.copy(), z)
    rk4_combine(z, np.zeros((4, n)), 1.0, z.copy())
    brake_step(z.copy(), z.copy(), z, z, np.ones(n), z.copy(), np.ones(n), 1e-3)
    stribeck_level(z, np.zeros((4, n)), 0.01)
    plant_stage(np.zeros((21, n)), 0, z, np.ones(2 + n))
    state = np.zeros((2, n))
    state.flags.writeable = False
    fl, fl_ro = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
    fl_ro.flags.writeable = False
    for u_ctrl in (z, ro):                       # the law's torque, or a read-only zero (no gravity, stop0 or float)
        for flags in (fl, fl_ro):                # this period's flags, or the quiet period's read-only none
            log_period(np.zeros((1, 8, n)), 0, z, ro, ro, ro, z, u_ctrl, state, flags, np.zeros((1, n), np.bool_))
    for bound in (z, ro):                        # the bounds this period, or the read-only none
        log_reference(np.zeros((1, n)), np.zeros((1, n)), np.zeros((1, n)), 0, z, z, bound, True)
