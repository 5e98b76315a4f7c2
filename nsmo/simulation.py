r"""The simulated plant: the true robot integrated at a finer step than the control period.

The plant obeys eq. (1) with the total joint torque τ = u + τ_d (eq. 2), integrated
by classical RK4 at ``dt / substeps`` with u held over each control period
(zero-order hold, as a real drive does). The controller and the observer only
see :func:`quantize`-d joint positions, like an encoder.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ._checks import as_vector, positive_scalar
from .errors import InputError

__all__ = ["Plant", "drive_open_loop", "quantize"]


def quantize(q: np.ndarray, counts_per_rev: float | None) -> np.ndarray:
    """Encoder reading of q: rounded to 2π/counts_per_rev (``None``: exact)."""
    if counts_per_rev is None:
        return np.array(q, dtype=float)
    step = 2 * np.pi / counts_per_rev
    return np.round(np.asarray(q) / step) * step


class Plant:
    """The true robot, integrated by RK4.

    Args:
        robot: The :class:`nsmo.Robot` used as the truth (it may differ from the model the
            observer uses, to test robustness).
        dt: Control period, s.
        substeps: RK4 steps per control period.
        q0, v0: Initial state.
    """

    def __init__(self, robot, dt: float, *, substeps: int = 10, q0=None, v0=None):
        self.robot = robot
        self.dt = positive_scalar(dt, "dt")
        if not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise InputError("substeps", f"expected an integer >= 1, got {substeps!r}")
        self.substeps = int(substeps)
        self.h = self.dt / self.substeps
        self.q = robot.neutral() if q0 is None else as_vector(q0, robot.n, "q0")
        self.v = np.zeros(robot.n) if v0 is None else as_vector(v0, robot.n, "v0")
        self.t = 0.0

    def step(self, u: np.ndarray, tau_ext: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None) -> None:
        """Advance one control period with torque u held and an external torque τ_d(t, q, v)."""
        fd = self.robot._forward_dynamics
        h, q, v, t = self.h, self.q, self.v, self.t
        zero = None if tau_ext is not None else u

        def acc(tt, qq, vv):
            return fd(qq, vv, zero if zero is not None else u + tau_ext(tt, qq, vv))

        for _ in range(self.substeps):
            a1 = acc(t, q, v)
            v2 = v + 0.5 * h * a1
            a2 = acc(t + 0.5 * h, q + 0.5 * h * v, v2)
            v3 = v + 0.5 * h * a2
            a3 = acc(t + 0.5 * h, q + 0.5 * h * v2, v3)
            v4 = v + h * a3
            a4 = acc(t + h, q + h * v3, v4)
            q = q + h / 6 * (v + 2 * v2 + 2 * v3 + v4)
            v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            t += h
        self.q, self.v, self.t = q, v, t


def drive_open_loop(robot, observer, disturbance: Callable[[float], np.ndarray], duration: float, *,
                    reference: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = None,
                    counts_per_rev: float | None = 2**16, noise_std: float = 0.0, kp: float = 100.0,
                    kd: float = 20.0, substeps: int = 5, seed: int = 0) -> dict[str, np.ndarray]:
    """Run an observer on an arm driven by known torques, the observer not in the loop.

    The torque is a computed-torque PD law on the *true* state towards ``reference``
    (default: hold the neutral pose), so the arm moves without running away while a
    known joint-space ``disturbance(t)`` acts. The observer sees only the encoder
    reading (quantized, plus optional Gaussian noise ``noise_std`` rad) and u.

    Returns:
        Arrays ``t``, ``q``, ``v`` (truth), ``d`` (true τ_d), ``qh``, ``vh``, ``dh`` (estimates).
    """
    n = robot.n
    dt = observer.dt
    q0 = robot.neutral() if reference is None else reference(0.0)[0]
    plant = Plant(robot, dt, substeps=substeps, q0=q0)
    rng = np.random.default_rng(seed)
    steps = int(round(duration / dt))
    out = {k: np.zeros((steps, n)) for k in ("q", "v", "d", "qh", "vh", "dh")}
    out["t"] = np.arange(steps) * dt
    u = np.zeros(n)
    hold = (q0, np.zeros(n))
    for k in range(steps):
        t = out["t"][k]
        y = quantize(plant.q, counts_per_rev)
        if noise_std > 0:
            y = y + rng.normal(0.0, noise_std, n)
        est = observer.update(y, u)
        qd, vd = hold if reference is None else reference(t)
        e, ed = qd - plant.q, vd - plant.v
        u = robot._mass_matrix(plant.q) @ (kp * e + kd * ed) + robot.nonlinear_effects(plant.q, plant.v)
        d = disturbance(t)
        for key, val in (("q", plant.q), ("v", plant.v), ("d", d), ("qh", est.q), ("vh", est.v), ("dh", est.tau_d)):
            out[key][k] = val
        plant.step(u, lambda tt, qq, vv: disturbance(tt))
    return out
