r"""The Lipschitz constant γ of g in Assumption 1 (eq. 4), estimated from Pinocchio's ABA derivatives."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._checks import scalar_or_vector

__all__ = ["LipschitzEstimate", "lipschitz_constant"]


@dataclass(frozen=True)
class LipschitzEstimate:
    r"""Result of :func:`lipschitz_constant`.

    Attributes:
        gamma: max over the samples of :math:`\|\partial g/\partial x\|_2`.
        q, v, u: The sample where the maximum was found.
        samples: How many samples were evaluated.
    """

    gamma: float
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    samples: int


def lipschitz_constant(robot, *, v_max=None, u_max=None, q_min=None, q_max=None, samples: int = 2000,
                       seed: int = 0) -> LipschitzEstimate:
    r"""Estimate γ of Assumption 1 (eq. 4) for :math:`g(x,u) = M^{-1}(q)[u - C(q,\dot q)\dot q - G(q) - F(\dot q)]`.

    On a box :math:`q \in [q_{min}, q_{max}]`, :math:`|\dot q| \le v_{max}`,
    :math:`|u| \le u_{max}`, the Lipschitz constant in x is the largest spectral norm of
    the Jacobian :math:`[\partial g/\partial q,\ \partial g/\partial \dot q]`, which
    Pinocchio's analytical ABA derivatives give exactly at each point (friction's
    :math:`-M^{-1}\partial F/\partial\dot q` added). The box is sampled at its
    corners' extremes and at random (a sampled maximum: an estimate, not a bound).

    Args:
        robot: A :class:`nsmo.Robot`.
        v_max, u_max: Velocity and torque bounds (default: the robot's limits, or 3 rad/s
            and 10 N m where the URDF gives none).
        q_min, q_max: Position box (default: the limits; ±π for continuous joints).
    """
    n = robot.n
    vmax = scalar_or_vector(np.where(np.isfinite(robot.v_max), robot.v_max, 3.0) if v_max is None else v_max, n, "v_max")
    umax = scalar_or_vector(np.where(np.isfinite(robot.tau_max), robot.tau_max, 10.0) if u_max is None else u_max, n, "u_max")
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi) if q_min is None else scalar_or_vector(q_min, n, "q_min")
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi) if q_max is None else scalar_or_vector(q_max, n, "q_max")
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    best = (-1.0, None, None, None)
    for k in range(int(samples)):
        q = rng.uniform(lo, hi)
        # Half the samples at the velocity/torque box's vertices, where |dg/dx| is largest.
        if k % 2:
            v = vmax * rng.choice([-1.0, 1.0], n)
            u = umax * rng.choice([-1.0, 1.0], n)
        else:
            v = rng.uniform(-vmax, vmax)
            u = rng.uniform(-umax, umax)
        tau = u - robot.friction_torque(v)
        pin.computeABADerivatives(robot.model, data, q, v, tau)
        Minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        dF = robot.viscous + robot.coulomb / robot.coulomb_velocity * (1.0 - np.tanh(v / robot.coulomb_velocity) ** 2)
        J = np.hstack([data.ddq_dq, data.ddq_dv - Minv * dF[None, :]])
        val = float(np.linalg.norm(J, 2))
        if val > best[0]:
            best = (val, q, v, u)
    return LipschitzEstimate(best[0], best[1], best[2], best[3], int(samples))
