"""The Lipschitz estimate of g from Pinocchio's ABA derivatives (nsmo/design/lipschitz.py)."""

import numpy as np
import pytest

import nsmo
from nsmo.design import (
    ObserverGains,
    certify_gamma,
    descriptor_form,
    design_observer,
    lipschitz_constant,
)


def test_lipschitz_constant_matches_finite_differences(paper_arm):
    est = lipschitz_constant(paper_arm, samples=300)
    q, v, u = est.q, est.v, est.u

    def g(x):
        qq, vv = x[:2], x[2:]
        return paper_arm.forward_dynamics(qq, vv, u)

    x0, h = np.concatenate([q, v]), 1e-6
    J = np.column_stack([(g(x0 + h * e) - g(x0 - h * e)) / (2 * h) for e in np.eye(4)])
    assert est.gamma == pytest.approx(np.linalg.norm(J, 2), rel=1e-5)
    # Both designs' certified γ exceed the arm's Lipschitz constant: Theorem 1 applies.
    for gains in (ObserverGains.paper(), design_observer(paper_arm, 1e-3)):
        assert certify_gamma(descriptor_form(2, gains.Phi), gains.L) > est.gamma


def test_lipschitz_constant_with_gravity_and_coulomb():
    robot = nsmo.load_robot("double_pendulum", coulomb=0.05, coulomb_velocity=0.1)
    est = lipschitz_constant(robot, v_max=2.0, u_max=1.0, samples=200, seed=3)
    q, v, u = est.q, est.v, est.u
    x0, h = np.concatenate([q, v]), 1e-6
    g = lambda x: robot.forward_dynamics(x[:2], x[2:], u)  # noqa: E731
    J = np.column_stack([(g(x0 + h * e) - g(x0 - h * e)) / (2 * h) for e in np.eye(4)])
    assert est.gamma == pytest.approx(np.linalg.norm(J, 2), rel=1e-4)


def test_lipschitz_estimate_reaches_the_corner_maximum(paper_arm):
    """On the paper arm (G = 0, planar) ‖∂g/∂x‖ depends on q2, v and u only, and is largest at the velocity/torque
    box's corners (C(q, q̇)q̇ is quadratic in q̇): a brute-force maximum over q2 and all 16 sign corners, which the
    sampled estimate must reach within 3 % (and not exceed by more than the q2 grid's resolution)."""
    import itertools

    import pinocchio as pin

    data = paper_arm.model.createData()
    brute = 0.0
    for q2 in np.linspace(-np.pi, np.pi, 181):
        for s in itertools.product([-1.0, 1.0], repeat=4):
            v, u = 6.0 * np.array(s[:2]), 10.0 * np.array(s[2:])
            pin.computeABADerivatives(paper_arm.model, data, np.array([0.0, q2]), v, u - paper_arm.friction(v))
            brute = max(brute, np.linalg.norm(np.hstack([data.ddq_dq, data.ddq_dv]), 2))
    est = lipschitz_constant(paper_arm, samples=2000)
    assert 0.97 * brute <= est.gamma <= 1.01 * brute


def test_lipschitz_constant_counts_the_coulomb_slope_at_rest():
    """Near q̇ = 0, F_c tanh(q̇/v_c) has slope F_c/v_c (here 5 N m s/rad): with |q̇| ≤ 1 mrad/s every sample is there,
    and the estimate matches finite differences of the friction-including forward dynamics."""
    robot = nsmo.load_robot("double_pendulum", coulomb=0.5, coulomb_velocity=0.1)
    est = lipschitz_constant(robot, v_max=1e-3, u_max=1.0, samples=50, seed=1)
    q, v, u = est.q, est.v, est.u
    x0, h = np.concatenate([q, v]), 1e-7
    g = lambda x: robot.forward_dynamics(x[:2], x[2:], u)  # noqa: E731
    J = np.column_stack([(g(x0 + h * e) - g(x0 - h * e)) / (2 * h) for e in np.eye(4)])
    assert est.gamma == pytest.approx(np.linalg.norm(J, 2), rel=1e-4)
    frictionless = lipschitz_constant(nsmo.load_robot("double_pendulum", coulomb=0.0, viscous=0.0), v_max=1e-3,
                                      u_max=1.0, samples=50, seed=1)
    assert est.gamma > 1.5 * frictionless.gamma                         # the slope really counts


def test_lipschitz_estimate_is_a_reproducible_frozen_record(paper_arm):
    import dataclasses

    a, b = lipschitz_constant(paper_arm, samples=40), lipschitz_constant(paper_arm, samples=40, seed=0)
    assert a.gamma == b.gamma and a.samples == 40                      # the default seed is 0: reproducible
    assert lipschitz_constant(paper_arm, samples=40, seed=1).gamma != a.gamma
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.gamma = 0.0
