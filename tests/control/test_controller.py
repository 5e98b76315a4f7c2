"""Sliding mode controller with the observer in the loop: tracking on the paper arm and on Panda."""

import numpy as np
import pytest

import nsmo
from nsmo.control import SlidingModeController
from nsmo.design import (
    ControllerGains,
    ObserverGains,
    design_controller,
    design_observer,
)
from nsmo.estimation.observer import SlidingModeObserver
from nsmo.sim import Plant, quantize

DT = 1e-3


def track(robot, og, cg, ref, duration, counts=2**16):
    obs, ctl = SlidingModeObserver(robot, og, DT), SlidingModeController(robot, cg, DT)
    q0 = ref(0.0)[0]
    plant = Plant(robot, DT, substeps=4, q0=q0)
    u = np.zeros(robot.n)
    err, torques = [], []
    for k in range(int(round(duration / DT))):
        t = k * DT
        y = quantize(plant.q, counts)
        est = obs.update(y, u)
        qd, vd, ad = ref(t)
        u = ctl.update(t, np.r_[qd, vd], np.r_[vd, ad], est, y)
        err.append(qd - plant.q)
        torques.append(u)
        plant.step(u)
    return np.array(err), np.array(torques)


def paper_ref(t):
    A, W = np.array([1.5, 5.0]), np.array([np.pi / 5, np.pi / 12])
    return A * np.sin(W * t), A * W * np.cos(W * t), -A * W**2 * np.sin(W * t)


def test_recommended_tracks_paper_reference(paper_arm):
    og = design_observer(paper_arm, DT)
    err, u = track(paper_arm, og, design_controller(paper_arm, og), paper_ref, 4.0)
    assert np.abs(err[500:]).max() < 2e-3
    assert np.sqrt((np.diff(u[500:], axis=0) ** 2).mean()) < 0.1   # no chattering


def test_paper_gains_track_but_chatter(paper_arm):
    """The paper's gains track, but eq. (30)'s switching magnitude makes u chatter by ~±18 N m."""
    err, u = track(paper_arm, ObserverGains.paper(), ControllerGains.paper(), paper_ref, 2.0)
    assert np.abs(err[500:]).max() < 5e-3
    assert np.abs(u[500:, 0]).max() > 15.0


def test_printed_sign_of_eq30_degrades_tracking(paper_arm):
    og = ObserverGains.paper()
    good, _ = track(paper_arm, og, ControllerGains.paper(og, switching="sat", boundary_layer=0.05), paper_ref, 2.0)
    bad, _ = track(paper_arm, og, ControllerGains.paper(og, switching="sat", boundary_layer=0.05, as_printed_sign=True),
                   paper_ref, 2.0)
    assert np.abs(bad[500:]).max() > 10 * np.abs(good[500:]).max()


def test_tracks_on_seven_joint_panda(panda):
    q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])
    A, W = 0.3 * np.ones(7), np.linspace(0.8, 1.6, 7)

    def ref(t):
        return q0 + A * np.sin(W * t), A * W * np.cos(W * t), -A * W**2 * np.sin(W * t)

    og = design_observer(panda, DT)
    err, _ = track(panda, og, design_controller(panda, og), ref, 2.0)
    assert np.abs(err[300:]).max() < 2e-3


def test_controller_bad_input(paper_arm):
    og = design_observer(paper_arm, DT)
    ctl = SlidingModeController(paper_arm, design_controller(paper_arm, og), DT)
    obs = SlidingModeObserver(paper_arm, og, DT)
    est = obs.update([0, 0], [0, 0])
    u = ctl.update(0.0, np.zeros(4), np.zeros(4), est, [0, 0])
    np.testing.assert_allclose(u, 0.0, atol=1e-12)
    with pytest.raises(nsmo.InputError, match=r"x_d: expected shape \(4,\)"):
        ctl.update(0.0, np.zeros(2), np.zeros(4), est, [0, 0])
    with pytest.raises(nsmo.InputError, match=r"q_measured: contains NaN"):
        ctl.update(0.0, np.zeros(4), np.zeros(4), est, [np.nan, 0])
    with pytest.raises(nsmo.InputError, match=r"gains.K: expected shape \(14, 14\)"):
        SlidingModeController(nsmo.load_robot("panda"), design_controller(paper_arm, og), DT)


def test_the_law_is_eqs_24_to_30_written_out(paper_arm, rng):
    """Two updates with random gains against eqs. (23)–(30) in NumPy: ς = x_d − x̂, ŝ = G(ς − ∫(A + K)ς) (the
    integral by the rectangle rule, ς of earlier periods), a = q̈_d + σ₃₀ρσ(ŝ_lower/ε) − (Kς)_lower − (L̄₁(y − q̂))_lower,
    u = M(q̂)a + C(q̂, q̂̇)q̂̇ + G(q̂) + F(q̂̇) (each joint's Coulomb term with its own v_c); and compensate_disturbance
    subtracts τ̂_d."""
    import dataclasses

    robot = paper_arm.modified(viscous=[0.3, 0.2], coulomb=[0.4, 0.1], coulomb_velocity=[0.05, 0.7])
    n = 2
    A = np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), np.zeros((n, n))]])
    R = rng.normal(size=(4, 4))
    gains = ControllerGains(K=-A - 3 * np.eye(4) + 0.3 * R, G=R @ R.T + np.eye(4), L1=rng.normal(size=(4, 2)),
                            rho=np.array([0.7, 1.3]), switching="tanh", boundary_layer=0.2)
    ctl = SlidingModeController(robot, gains, DT)
    comp = SlidingModeController(robot, dataclasses.replace(gains, compensate_disturbance=True), DT)
    integral = np.zeros(4)
    for _ in range(2):
        xd, xdd = rng.normal(size=4), rng.normal(size=4)
        qh, vh, y, tau = rng.normal(size=2), rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
        est = nsmo.Estimate(q=qh, v=vh, tau_d=tau, f_d=np.zeros(2), s=np.zeros(2))
        vs = xd - np.r_[qh, vh]
        s = gains.G @ (vs - integral)
        integral = integral + (A + gains.K) @ vs * DT
        a = xdd[n:] + gains.rho * np.tanh(s[n:] / 0.2) - (gains.K @ vs)[n:] - (gains.L1 @ (y - qh))[n:]
        want = robot.mass_matrix(qh) @ a + robot.nonlinear_effects(qh, vh)      # C q̂̇ + G + F(q̂̇)
        np.testing.assert_allclose(ctl.update(0.0, xd, xdd, est, y), want, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(ctl.s, s, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(comp.update(0.0, xd, xdd, est, y), want - tau, rtol=1e-10, atol=1e-12)


def test_unwind_takes_back_the_last_increment_on_the_given_joints(rng):
    """After update + unwind(joint j), the eq. (24) integral's rows j and n + j are what they were before the update
    (seen in the next ŝ); the other joint keeps its increment. On 6 joints, ŝ has 2n = 12 entries."""
    robot = nsmo.load_robot("ur5")
    n = robot.n
    og = design_observer(robot, DT)
    cg = design_controller(robot, og)
    x0 = np.r_[robot.neutral(), np.zeros(n)]
    est0 = nsmo.Estimate(q=x0[:n], v=np.zeros(n), tau_d=np.zeros(n), f_d=np.zeros(n), s=np.zeros(n))
    xd1, xd2, xdd = x0 + rng.normal(0, 0.1, 2 * n), x0 + rng.normal(0, 0.1, 2 * n), np.zeros(2 * n)

    def s_after(unwind):
        ctl = SlidingModeController(robot, cg, DT)
        ctl.update(0.0, xd1, xdd, est0, x0[:n])
        if unwind is not None:
            ctl.unwind(unwind)
        ctl.update(DT, xd2, xdd, est0, x0[:n])
        assert ctl.s.shape == (2 * n,)
        return ctl.s.copy()

    fresh = SlidingModeController(robot, cg, DT)
    fresh.update(0.0, xd2, xdd, est0, x0[:n])
    np.testing.assert_allclose(s_after(np.ones(n, bool)), fresh.s, rtol=1e-12, atol=1e-15)
    kept, part = s_after(None), s_after(np.arange(n) == 4)
    G, A_K = cg.G, np.block([[np.zeros((n, n)), np.eye(n)], [np.zeros((n, n)), np.zeros((n, n))]]) + cg.K
    inc = A_K @ (xd1 - x0) * DT                                      # the first update's increment
    inc[[4, n + 4]] = 0.0
    np.testing.assert_allclose(part, G @ ((xd2 - x0) - inc), rtol=1e-10, atol=1e-13)
    assert np.abs(part - kept).max() > 1e-9


@pytest.mark.parametrize("name", ["paper_2dof", "ur5"])
def test_bad_input_names_the_vector_and_keeps_the_integral(name):
    robot = nsmo.load_robot(name)
    n = robot.n
    ctl = SlidingModeController(robot, design_controller(robot, design_observer(robot, DT)), DT)
    z, z2 = np.zeros(n), np.zeros(2 * n)
    est = nsmo.Estimate(q=z, v=z, tau_d=z, f_d=z, s=z)
    ctl.update(0.0, np.full(2 * n, 0.1), z2, est, z)
    before = ctl._V[0].copy()
    bad = lambda m, i, x=np.nan: np.where(np.arange(m) == i, x, 0.0)  # noqa: E731
    for args, match in (((bad(2 * n, 1), z2, est, z), r"x_d: contains NaN .*\[1\]"),
                        ((z2, bad(2 * n, 2, np.inf), est, z), r"xdot_d: contains NaN .*\[2\]"),
                        ((z2, z2, est, bad(n, 1)), r"q_measured: contains NaN .*\[1\]"),
                        ((z2, z2, est._replace(v=bad(n, 0)), z), r"estimate.v: contains NaN .*\[0\]")):
        with pytest.raises(nsmo.InputError, match=match):
            ctl.update(0.0, *args)
        np.testing.assert_array_equal(ctl._V[0], before)
    ctl.reset()                                    # integral and ŝ back to zero: the next update is a fresh one's
    assert not ctl.s.any()
    fresh = SlidingModeController(robot, ctl.gains, DT)
    np.testing.assert_array_equal(ctl.update(0.0, np.full(2 * n, 0.2), z2, est, z),
                                  fresh.update(0.0, np.full(2 * n, 0.2), z2, est, z))
