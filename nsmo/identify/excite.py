r"""Excitation trajectories for identification: finite Fourier series with an optimized condition number.

Per joint i, a finite Fourier series of N harmonics of the base frequency
:math:`\omega_f = 2\pi/T` (Swevers, Ganseman, Tükel, De Schutter, Van Brussel, "Optimal Robot
Excitation and Identification", IEEE T-RA 1997):

.. math::

    q_i(t) = c_i + \sum_{l=1}^{N} \frac{a_{il}}{\omega_f l}\sin(\omega_f l t)
                 - \frac{b_{il}}{\omega_f l}\cos(\omega_f l t),
    \qquad \dot q_i(t) = \sum_{l=1}^{N} a_{il}\cos(\omega_f l t) + b_{il}\sin(\omega_f l t).

It is periodic over T, and starts and ends at rest at the pose :math:`q_0` when
:math:`\sum_l a_{il} = 0` (no velocity), :math:`\sum_l l\,b_{il} = 0` (no acceleration) and
:math:`c_i = q_{0,i} + \sum_l b_{il}/(\omega_f l)`; nsmo eliminates :math:`a_{i1}, b_{i1}` with
these, so every candidate satisfies them exactly. The free coefficients minimize the
condition number of the base regressor stacked over the trajectory (:mod:`nsmo.identify.regressor`)
by ``scipy.optimize.minimize`` (SLSQP), subject to the position limits (and a largest
excursion from q₀), the velocity limits and the torque limits of the nominal model, each with
a margin, checked on a dense time grid.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._files import atomic_write
from ..errors import IdentificationError, InputError
from .regressor import base_parameters, stack

__all__ = ["FourierTrajectory", "excite", "sinusoid_condition", "start_pose", "write_trajectory"]


@dataclass(frozen=True)
class FourierTrajectory:
    """q(t) of the module docstring: ``a``, ``b`` (n × N), ``offset`` c (n,), ``period`` T."""

    a: np.ndarray
    b: np.ndarray
    offset: np.ndarray
    period: float

    @property
    def harmonics(self) -> int:
        return self.a.shape[1]

    def sample(self, t):
        """q, q̇, q̈ at the times t (m,), each (m, n); held at rest after one period."""
        t = np.asarray(t, dtype=float)
        w = 2 * np.pi / self.period
        ell = np.arange(1, self.harmonics + 1)
        tt = np.clip(t, 0.0, self.period)[:, None, None]
        arg = w * ell[None, None, :] * tt
        s, c = np.sin(arg), np.cos(arg)
        A, B = self.a[None], self.b[None]
        q = self.offset + (A / (w * ell) * s - B / (w * ell) * c).sum(-1)
        v = (A * c + B * s).sum(-1)
        acc = (w * ell * (-A * s + B * c)).sum(-1)
        after = (t > self.period)[:, None]
        return q, np.where(after, 0.0, v), np.where(after, 0.0, acc)


def _trajectory(x: np.ndarray, n: int, N: int, q0: np.ndarray, T: float) -> FourierTrajectory:
    """Coefficients from the free ones (l = 2..N per joint), with the rest conditions imposed exactly."""
    w = 2 * np.pi / T
    free = x.reshape(n, 2, N - 1)
    a = np.empty((n, N))
    b = np.empty((n, N))
    a[:, 1:], b[:, 1:] = free[:, 0], free[:, 1]
    ell = np.arange(2, N + 1)
    a[:, 0] = -a[:, 1:].sum(axis=1)                       # q̇(0) = 0
    b[:, 0] = -(ell * b[:, 1:]).sum(axis=1)               # q̈(0) = 0
    c = q0 + (b / (w * np.arange(1, N + 1))).sum(axis=1)  # q(0) = q0
    return FourierTrajectory(a, b, c, T)


def _cond(robot, base_cols, q, v, a) -> float:
    W = stack(robot, q, v, a)[:, base_cols]
    s = np.linalg.svd(W, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else 1e12


#: Bounds of an excitation's design: an hour-long period or thousands of harmonics are a typing mistake (and would
#: exhaust memory), as is a sample rate beyond what any arm's interface runs at.
MAX_DURATION, MAX_HARMONICS, MAX_RATE = 3600.0, 50, 10_000.0


def _check_design(duration, max_excursion, margin) -> None:
    if not (np.isfinite(duration) and 0 < duration <= MAX_DURATION):
        raise InputError("duration", f"expected a period in (0, {MAX_DURATION:g}] s, got {duration!r}")
    if not (np.isfinite(max_excursion) and max_excursion > 0):
        raise InputError("max_excursion", f"expected a positive distance (rad or m), got {max_excursion!r}")
    if not (np.isfinite(margin) and 0 <= margin < 0.5):
        raise InputError("margin", f"expected a fraction in [0, 0.5) of the limits kept free, got {margin!r}")


def start_pose(robot, margin: float = 0.1) -> tuple[np.ndarray, list[str]]:
    """The default start pose of an excitation: the robot's neutral pose, and the middle of the position range on the
    joints where neutral is outside the range less ``margin`` of it at each end (an FR3's joint 4 and 6: q = 0 is
    beyond their limits). Returns the pose and the names of the joints moved to their middle."""
    q = robot.neutral().astype(float)
    lo, hi = robot.q_min, robot.q_max
    span = np.where(np.isfinite(hi - lo), hi - lo, 0.0)
    out = (q < lo + margin * span) | (q > hi - margin * span)
    q[out] = 0.5 * (lo[out] + hi[out])
    return q, [robot.joint_names[i] for i in np.flatnonzero(out)]


def _limits(robot, q0, max_excursion, margin):
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.inf)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.inf)
    span = np.where(np.isfinite(hi - lo), hi - lo, 0.0)
    lo, hi = lo + margin * span, hi - margin * span
    lo, hi = np.maximum(lo, q0 - max_excursion), np.minimum(hi, q0 + max_excursion)
    if np.any(q0 < lo - 1e-12) or np.any(q0 > hi + 1e-12):
        bad = [robot.joint_names[i] for i in np.nonzero((q0 < lo - 1e-12) | (q0 > hi + 1e-12))[0]]
        raise InputError("pose", f"the start pose is outside the position limits (with the margin) on {bad}")
    vmax = np.where(np.isfinite(robot.v_max), robot.v_max, 3.0) * (1 - margin)
    tmax = np.where(np.isfinite(robot.tau_max), robot.tau_max, np.inf) * (1 - margin)
    return lo, hi, vmax, tmax


def sinusoid_condition(robot, duration: float, *, q0=None, max_excursion: float = 1.0, margin: float = 0.1,
                       points: int = 120) -> float:
    """Condition number of a single-frequency sinusoid, q_i = q0_i + A_i sin(ω_f t + 2π i/n) (period T, the
    joints' phases spread), with the largest amplitude the same position and velocity bounds allow: the
    baseline an optimized excitation is compared with."""
    _check_design(duration, max_excursion, margin)
    q0 = start_pose(robot, margin)[0] if q0 is None else np.asarray(q0, dtype=float)
    lo, hi, vmax, _ = _limits(robot, q0, max_excursion, margin)
    w = 2 * np.pi / duration
    amp = np.minimum(np.minimum(hi - q0, q0 - lo), vmax / w)
    phase = 2 * np.pi * np.arange(robot.n) / robot.n
    t = np.linspace(0, duration, points, endpoint=False)[:, None]
    q = q0 + amp * np.sin(w * t + phase)
    v = amp * w * np.cos(w * t + phase)
    a = -amp * w**2 * np.sin(w * t + phase)
    base = base_parameters(robot)
    return _cond(robot, base.independent, q, v, a)


def excite(robot, duration: float = 20.0, *, harmonics: int = 5, q0=None, max_excursion: float = 1.0,
           margin: float = 0.1, points: int = 120, check_points: int = 400, iterations: int = 60,
           seed: int = 0) -> tuple[FourierTrajectory, float]:
    """An optimized excitation trajectory; returns it and its condition number.

    Args:
        robot: The nominal :class:`nsmo.Robot` (limits and the torque check).
        duration: T, s: one period of the series (base frequency 1/T).
        harmonics: N.
        q0: Start and end pose (default :func:`start_pose`: neutral, or the middle of the range where neutral is
            outside it).
        max_excursion: Largest distance of any joint from q0 (rad or m), besides its limits.
        margin: Fraction of the position range, of the velocity and of the torque limit kept free.
        points: Time samples the condition number is computed on; check_points: samples the
            limits are checked on.
        iterations: Largest number of SLSQP iterations.

    Raises:
        IdentificationError: No trajectory within the limits was found.
    """
    from scipy.optimize import minimize

    n, N = robot.n, int(harmonics)
    if not 2 <= N <= MAX_HARMONICS:
        raise InputError("harmonics", f"expected 2 to {MAX_HARMONICS} harmonics, got {harmonics!r}")
    _check_design(duration, max_excursion, margin)
    q0 = start_pose(robot, margin)[0] if q0 is None else np.asarray(q0, dtype=float)
    lo, hi, vmax, tmax = _limits(robot, q0, max_excursion, margin)
    base = base_parameters(robot)
    cols = base.independent
    tc = np.linspace(0, duration, points, endpoint=False)
    tk = np.linspace(0, duration, check_points)
    data = robot.model.createData()
    w = 2 * np.pi / duration
    # a feasible start: small random coefficients, scaled to half of what the limits allow
    rng = np.random.default_rng(seed)
    x0 = rng.normal(size=n * 2 * (N - 1))
    room = np.minimum(np.minimum(hi - q0, q0 - lo), vmax / w)
    tr = _trajectory(x0, n, N, q0, duration)
    q, _, _ = tr.sample(tk)
    x0 *= 0.5 * float(np.min(room / np.maximum(np.abs(q - q0).max(axis=0), 1e-9)))

    def cost(x):
        q, v, a = _trajectory(x, n, N, q0, duration).sample(tc)
        return np.log10(_cond(robot, cols, q, v, a))

    def limits(x):
        q, v, a = _trajectory(x, n, N, q0, duration).sample(tk)
        out = [(q - lo).ravel(), (hi - q).ravel(), (vmax - np.abs(v)).ravel()]
        if np.isfinite(tmax).any():
            import pinocchio as pin

            tau = np.array([pin.rnea(robot.model, data, q[k], v[k], a[k]) for k in range(0, len(tk), 4)])
            tau += robot.viscous * v[::4] + robot.coulomb * np.tanh(v[::4] / robot.coulomb_velocity)
            fin = np.isfinite(tmax)
            out.append((tmax[fin] - np.abs(tau[:, fin])).ravel())
        return np.concatenate(out)

    res = minimize(cost, x0, method="SLSQP", constraints=[{"type": "ineq", "fun": limits}],
                   options={"maxiter": int(iterations), "ftol": 1e-4})
    x = res.x if limits(res.x).min() >= -1e-9 else x0
    if limits(x).min() < -1e-9:
        raise IdentificationError("no excitation trajectory within the limits was found: allow a larger "
                                  "--max-excursion or a longer --duration")
    traj = _trajectory(x, n, N, q0, duration)
    q, v, a = traj.sample(tc)
    return traj, _cond(robot, cols, q, v, a)



def write_trajectory(traj: FourierTrajectory, joint_names, path, rate: float = 1000.0):
    """Write the trajectory sampled at ``rate`` as CSV: header ``t, q.<joint>..., v.<joint>..., a.<joint>...``."""
    from pathlib import Path

    path = Path(path)
    if not (np.isfinite(rate) and 0 < rate <= MAX_RATE):
        raise InputError("rate", f"expected a sample rate in (0, {MAX_RATE:g}] Hz, got {rate!r}")
    t = np.arange(int(round(traj.period * rate)) + 1) / rate
    q, v, a = traj.sample(t)
    header = ["t"] + [f"{k}.{j}" for k in ("q", "v", "a") for j in joint_names]
    return atomic_write(path, lambda tmp: np.savetxt(tmp, np.column_stack([t, q, v, a]), delimiter=",",
                                                     header=",".join(header), comments="", fmt="%.17g"))
