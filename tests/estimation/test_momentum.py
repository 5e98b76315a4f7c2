"""Momentum observer baseline: converges to a constant disturbance; its filter has the stated time constant."""

import numpy as np
import pytest

import nsmo
from nsmo.estimation import MomentumObserver
from _shared import ConstantTorque
from nsmo.sim import Plant

DT = 1e-3


@pytest.mark.parametrize("name", ["paper_2dof", "ur5"])
def test_converges_to_constant_disturbance_with_exact_velocity(name):
    robot = nsmo.load_robot(name)
    q0 = robot.neutral() + 0.2
    plant = Plant(robot, DT, substeps=4, q0=q0)
    obs = MomentumObserver(robot, 50.0, DT)
    tau_d = np.linspace(0.5, -0.8, robot.n)
    u = np.zeros(robot.n)
    r = []
    for k in range(600):
        est = obs.update(plant.q, u, v=plant.v)
        r.append(est.tau_d)
        # PD + gravity on the true state keeps the arm near q0 while tau_d acts from t = 0.1 s.
        u = robot.mass_matrix(plant.q) @ (100 * (q0 - plant.q) - 20 * plant.v) + robot.nonlinear_effects(plant.q, plant.v)
        plant.step(u, ConstantTorque(tau_d if k >= 100 else np.zeros(robot.n)))
    r = np.array(r)
    # First order with time constant 1/K = 20 ms: 5 time constants after onset, within 1 %.
    np.testing.assert_allclose(r[-1], tau_d, rtol=1e-2, atol=2e-3)
    # 63 % after one time constant (the ZOH of u costs about a sample).
    k63 = 100 + int(round(0.02 / DT)) + 1
    np.testing.assert_allclose(r[k63] / tau_d, 1 - np.exp(-1), atol=0.06)


def test_velocity_filter_time_constant(paper_arm):
    Tf = 0.01
    obs = MomentumObserver(paper_arm, 20.0, DT, filter_time_constant=Tf)
    obs.update([0.0, 0.0], [0, 0])
    vs = []
    for k in range(1, 101):          # a unit velocity step: q ramps at 1 rad/s from t = 0
        vs.append(obs.update([k * DT, 0.0], [0, 0]).v[0])
    vs = np.array(vs)
    # v_k = 1 − e^{−k dt / T_f} exactly (the raw finite difference is exactly 1 here).
    np.testing.assert_allclose(vs, 1 - np.exp(-np.arange(1, 101) * DT / Tf), atol=1e-12)
    assert abs(vs[int(Tf / DT) - 1] - (1 - np.exp(-1))) < 1e-12


def test_bad_input(paper_arm):
    with pytest.raises(nsmo.InputError, match="gain: expected a positive gain"):
        MomentumObserver(paper_arm, -1.0, DT)
    obs = MomentumObserver(paper_arm, 20.0, DT)
    obs.update([0, 0], [0, 0])
    with pytest.raises(nsmo.InputError, match=r"q: contains NaN"):
        obs.update([np.nan, 0], [0, 0])
    assert obs.filter_time_constant == pytest.approx(1 / 80)


def test_f_d_is_M_inverse_tau_and_bad_input_changes_nothing(ur5, rng):
    obs = MomentumObserver(ur5, 50.0, DT)
    q = ur5.neutral() + 0.3
    for _ in range(50):
        q = q + rng.normal(0, 1e-3, ur5.n)
        est = obs.update(q, rng.normal(0, 2, ur5.n))
    np.testing.assert_allclose(ur5.mass_matrix(q) @ est.f_d, est.tau_d, rtol=1e-10, atol=1e-12)
    bad = q.copy()
    bad[3] = np.nan
    with pytest.raises(nsmo.InputError, match=r"q: contains NaN or inf at index \[3\]"):
        obs.update(bad, np.zeros(ur5.n))
    again = obs.update(q, np.zeros(ur5.n))     # as if the bad sample never came
    ref = MomentumObserver(ur5, 50.0, DT)
    rng2 = np.random.default_rng(12345)
    q2 = ur5.neutral() + 0.3
    for _ in range(50):
        q2 = q2 + rng2.normal(0, 1e-3, ur5.n)
        ref.update(q2, rng2.normal(0, 2, ur5.n))
    np.testing.assert_array_equal(again.tau_d, ref.update(q2, np.zeros(ur5.n)).tau_d)


def test_residual_stays_zero_on_a_freely_moving_arm():
    """No disturbance, UR5 swinging at up to ~2 rad/s with exact velocities: r = K_O(p − p(0) − ∫(u + Cᵀq̇ − G − F + r))
    stays ≈ 0 (it is exactly 0 in continuous time, since ṗ = u + Cᵀq̇ − G − F). Using C instead of Cᵀ leaves
    (C − Cᵀ)q̇ in it, several N m at these speeds."""
    robot = nsmo.load_robot("ur5").modified(viscous=np.full(6, 0.5), coulomb=np.full(6, 0.3))
    q0 = robot.neutral() + np.array([0.0, -1.0, 1.0, -0.5, 0.5, 0.0])
    plant = Plant(robot, DT, substeps=8, q0=q0, v0=np.array([1.5, -1.0, 2.0, 1.0, -1.5, 2.0]))
    obs = MomentumObserver(robot, 50.0, DT)
    u = np.zeros(robot.n)
    r = []
    for k in range(500):
        r.append(obs.update(plant.q, u, v=plant.v).tau_d)
        u = robot.gravity(plant.q) + 2.0 * np.sin(3 * k * DT + np.arange(6))   # gravity held, a torque that varies
        plant.step(u)
    assert np.abs(plant.v).max() > 1.0                                       # still moving fast at the end
    assert np.abs(np.array(r)).max() < 0.05


def test_estimate_fields_and_gain_check(paper_arm):
    """The estimate's q is the reading, v the filtered velocity; any positive gain is accepted (0.5 too)."""
    obs = MomentumObserver(paper_arm, 0.5, DT)
    obs.update([0.1, 0.2], [0.0, 0.0])
    est = obs.update([0.1005, 0.199], [0.0, 0.0])
    assert est.q.tolist() == [0.1005, 0.199] and not np.array_equal(est.q, est.v)
    for bad in (0.0, -1.0, [1.0, 2.0, 3.0]):
        with pytest.raises(nsmo.InputError):
            MomentumObserver(paper_arm, bad, DT)
