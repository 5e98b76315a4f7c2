"""ControlCycle: the fused loop gives what the three public objects give in turn, and guards its input."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import nsmo
from nsmo.control import ControlCycle
from nsmo.control import Protection
from nsmo.detect import ProtectionParams
from nsmo.sim import Plant, quantize
from nsmo.sim.environment import Environment, TorqueEvent

DT = 1e-3


def _reference(t, n):
    w = np.linspace(0.5, 1.2, n)
    return 0.3 * np.sin(w * t), 0.3 * w * np.cos(w * t), -0.3 * w**2 * np.sin(w * t)


@pytest.mark.parametrize("name, strategy, bounds, compensate", [("paper_2dof", 2, "any", False), ("ur5", 1, "any", True),
                                                               ("panda", 2, "always", False)])
def test_cycle_equals_the_public_objects_in_turn(name, strategy, bounds, compensate):
    """Through a torque event that raises the flags, a reaction and a return, a one-sample encoder glitch and a
    reading that jumps and stays (rejected, then re-locked): same torques to 1e-9. The cycle's fused path (Fig. 5's
    band) takes the tracking and the return periods: on the paper arm and the UR5 with the bounds on the return's only,
    on the Panda with the bounds always."""
    robot = nsmo.load_robot(name)
    n = robot.n
    og = nsmo.design_observer(robot, DT)
    cg = nsmo.design_controller(robot, og)
    if compensate:                                               # u less τ̂_d (not in the paper)
        cg = dataclasses.replace(cg, compensate_disturbance=True)
    pp = dict(n=n, strategy=strategy, tau_s=np.full(n, 1.0), delta=np.full(n, 4.0), k=np.full(n, 0.5), bounds=bounds,
              return_time=0.2)
    cycle = ControlCycle(robot, og, cg, ProtectionParams(**pp), DT)
    obs = nsmo.SlidingModeObserver(robot, og, DT)
    ctl = nsmo.SlidingModeController(robot, cg, DT)
    prot = Protection(ProtectionParams(**pp), DT, tau_max=robot.tau_max, v_max=robot.v_max)
    gdata = robot.model.createData()
    push = np.zeros(n)
    push[1] = 6.0
    env = Environment(robot, [TorqueEvent("push", 0.3, 0.5, push, shape="pulse")])
    q0 = _reference(0.0, n)[0] + robot.neutral()
    plant = Plant(robot, DT, substeps=2, q0=q0)
    u_ref = np.zeros(n)
    modes = set()
    for k in range(900):
        t = k * DT
        env.discrete_update(t, DT, plant.q, plant.v)
        y = quantize(plant.q, 2**16)
        if k == 650:
            y[0] += 0.3                                          # a glitch: predicted through
        if k >= 750:
            y[n - 1] += 0.05                                     # a steady offset: rejected, then re-locked
        qd, vd, ad = _reference(t, n)
        qd = qd + robot.neutral()
        u = cycle.step(y, qd, vd, ad)
        # The same period through the public API.
        est = obs.update(y, u_ref)
        ref = prot.reference(qd, vd, ad, y, est)
        if prot.released:
            ctl.reset()
        uc = ctl.update(t, np.concatenate([ref.q_d, ref.v_d]), np.concatenate([ref.v_d, ref.a_d]), est, y)
        bias = pin.computeGeneralizedGravity(robot.model, gdata, est.q) if robot.gravity_loaded and prot.bounding else None
        u_ref = prot.limit(uc, est, ref.flags, bias)
        hit = np.abs(u_ref) > robot.tau_max                      # the drives' effort limits, with anti-windup
        if hit.any():
            ctl.unwind(hit)
            u_ref = np.clip(u_ref, -robot.tau_max, robot.tau_max)
        np.testing.assert_allclose(cycle.estimate.tau_d, est.tau_d, atol=1e-9)
        np.testing.assert_allclose(u, u_ref, atol=1e-9, err_msg=f"t = {t:.3f}")
        assert cycle.reference.mode == ref.mode and cycle.reference.labels == ref.labels
        np.testing.assert_allclose(cycle.reference.q_d, ref.q_d, atol=1e-12)
        modes.add(ref.mode)
        plant.step(u, env)
    assert modes == {"track", "react", "return"}      # the comparison covered every branch
    assert cycle.observer.rejected[0] == 1 and cycle.observer.relocked.tolist() == [0] * (n - 1) + [1]
    assert cycle.observer.rejected.tolist() == obs.rejected.tolist()


def test_compiled_reaction_matches_the_equations(rng):
    """Random states, 6 joints: the reference is eqs. (38)–(39) with Table I's l_s = sgn τ̂ sgn q̂̇ (Remark 1: 0 at rest),
    the bounds eq. (36) on flagged joints, the torque eq. (35); written out here in NumPy."""
    n = 6
    p = ProtectionParams(n=n, strategy=2, tau_s=rng.uniform(0.5, 2, n), delta=rng.uniform(1, 5, n),
                         k=rng.uniform(0.2, 2, n), k_s=rng.uniform(0.5, 2, n), bounds="flagged")
    for _ in range(50):
        prot = Protection(p, DT)
        tau = rng.normal(0, 2, n)
        v = rng.normal(0, 1, n)
        v[0] = 0.0                                        # Remark 1: at rest, no yield
        side = rng.choice([-1.0, 1.0], n)
        y = rng.normal(size=n)
        est = nsmo.Estimate(q=y, v=v, tau_d=tau, f_d=tau, s=np.zeros(n))
        out = prot.reference(np.zeros(n), np.zeros(n), np.zeros(n), y, est, phi_p=side)
        flags = np.abs(tau) > p.tau_s
        l_s = np.sign(tau) * np.sign(v)
        labels = np.where(np.sign(side) == np.sign(tau), "ball pushing", "rope pulling").tolist()
        vr = l_s * v * np.exp(np.minimum(l_s * p.k_s * (np.abs(tau) - p.tau_s), 5.0))
        vr = np.where(flags & (np.abs(v) > p.v_zero), vr, 0.0)
        np.testing.assert_array_equal(out.flags, flags)
        if flags.any():
            assert out.mode == "react"
            np.testing.assert_allclose(out.v_d, vr, rtol=1e-13, atol=1e-15)
            np.testing.assert_allclose(out.q_d, y + p.delta_t * vr, rtol=1e-13, atol=1e-15)
            assert out.labels == [lab if f else None for lab, f in zip(labels, flags)]
            u = rng.normal(0, 5, n)
            b = np.where(flags, p.delta * np.exp(-np.abs(p.k * tau)), np.inf)
            np.testing.assert_allclose(prot.limit(u, est, out.flags), np.clip(u, -b, b), rtol=1e-13)
            np.testing.assert_allclose(prot.bound, b, rtol=1e-13)


def test_bad_input_names_the_vector_and_changes_nothing(paper_arm):
    og = nsmo.design_observer(paper_arm, DT)
    cycle = ControlCycle(paper_arm, og, nsmo.design_controller(paper_arm, og), None, DT)
    q = np.array([0.1, 0.2])
    z = np.zeros(2)
    for _ in range(5):
        cycle.step(q, q, z, z)
    state, u = cycle.observer.state, cycle.u.copy()
    for args, match in (((q, q, z, np.array([0.0, np.nan])), r"a_d.*index \[1\]"),
                        ((np.array([0.1, 0.2, 0.3]), q, z, z), r"y: expected shape \(2,\)"),
                        ((np.array([0.1]), q, z, z), r"y: expected shape \(2,\)"),
                        ((q, [0.1], z, z), r"q_d"),
                        ((q, np.array([0.1]), z, z), r"q_d: expected shape \(2,\)"),
                        ((q, q, np.zeros(3), z), r"v_d: expected shape \(2,\)"),
                        ((q, q, np.array([np.inf, 0.0]), z), r"v_d.*index \[0\]"),
                        ((np.array(["a", "b"]), q, z, z), r"y: expected a numeric vector"),     # not the fused
                        ((q, q, np.array([1j, 0j]), z), r"v_d: expected a real vector"),        # path's dtype
                        ((q.reshape(2, 1), q, z, z), r"y: expected shape \(2,\)"),             # nor its ndim
                        ((q, q, z, np.zeros((1, 2))), r"a_d: expected shape \(2,\)")):
        with pytest.raises(nsmo.InputError, match=match):
            cycle.step(*args)
        np.testing.assert_array_equal(cycle.observer.state, state)
        np.testing.assert_array_equal(cycle.u, u)
    for applied, match in ((np.array([0.0, np.nan]), r"u_applied.*index \[1\]"),
                           (np.zeros(3), r"u_applied: expected shape \(2,\)")):
        with pytest.raises(nsmo.InputError, match=match):       # the torque that acted, checked as the rest
            cycle.step(q, q, z, z, u_applied=applied)
        np.testing.assert_array_equal(cycle.observer.state, state)
        np.testing.assert_array_equal(cycle.u, u)
    # Lists, integer and non-contiguous arrays are accepted (converted), with the same result.
    ref = ControlCycle(paper_arm, og, nsmo.design_controller(paper_arm, og), None, DT)
    for _ in range(5):
        ref.step(q, q, z, z)
    a = cycle.step([0.1, 0.2], np.array([0.1, 0.2, 9.0])[:2], np.zeros(4)[::2], np.zeros(2, dtype=int))
    np.testing.assert_array_equal(a, ref.step(q, q, z, z))
    # Strided and read-only float vectors: the same torque (not the fused path's signature: the checked path's).
    frozen = np.array([0.1, 0.2])
    frozen.flags.writeable = False
    a = cycle.step(np.array([0.1, 7.0, 0.2])[::2], frozen, np.zeros(6)[::3], z).copy()
    np.testing.assert_array_equal(a, ref.step(q, q, z, z))


def test_observer_is_fed_the_applied_torque(paper_arm):
    """A drive that delivers 70 % of the command: told so, the observer sees no phantom disturbance;
    not told, it reads the missing 30 % as one, τ̂_d ≈ −0.3 u."""
    og = nsmo.design_observer(paper_arm, DT)
    cg = nsmo.design_controller(paper_arm, og)
    runs = {}
    for tell in (False, True):
        cycle = ControlCycle(paper_arm, og, cg, None, DT)
        plant = Plant(paper_arm, DT, substeps=2)
        applied = np.zeros(2)
        for k in range(600):
            t = k * DT
            qd, vd, ad = _reference(t, 2)
            u = cycle.step(quantize(plant.q, 2**20), qd, vd, ad, u_applied=applied if tell else None)
            applied = 0.7 * u
            plant.step(applied)
        runs[tell] = (cycle.estimate.tau_d.copy(), u.copy())
    tau_told, _ = runs[True]
    tau_untold, u = runs[False]
    assert np.abs(u).max() > 0.05                               # the arm is being driven
    assert np.abs(tau_told).max() < 0.1 * np.abs(0.3 * u).max()
    np.testing.assert_allclose(tau_untold, -0.3 * u, atol=0.2 * np.abs(0.3 * u).max())
    with pytest.raises(nsmo.InputError, match="u_applied"):
        cycle.step(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), u_applied=[np.nan, 0.0])


def test_torque_never_exceeds_the_effort_limits(paper_arm):
    """a_d = 1e12 asks for 1e11 N m: the cycle commands ±10 N m (the URDF's effort limit), feeds the observer
    that, and after the demand ends tracks again (anti-windup: the saturated periods are not integrated)."""
    og = nsmo.design_observer(paper_arm, DT)
    cg = nsmo.design_controller(paper_arm, og)
    runs = {}
    for limit in (None, 4.0):
        cycle = ControlCycle(paper_arm, og, cg, None, DT, torque_limit=limit)
        plant = Plant(paper_arm, DT, substeps=2)
        worst = 0.0
        for k in range(1500):
            qd, vd, ad = _reference(k * DT, 2)
            if 200 <= k < 260:
                ad = ad + 1e12
            u = cycle.step(quantize(plant.q, 2**16), qd, vd, ad)
            worst = max(worst, np.abs(u).max())
            if 200 <= k < 260:
                assert cycle.saturated
            plant.step(u)
        runs[limit] = (worst, np.abs(qd - plant.q).max())
    assert runs[None][0] == pytest.approx(10.0) and runs[4.0][0] == pytest.approx(4.0)
    assert runs[None][1] < 0.01 and runs[4.0][1] < 0.01             # tracking again 1.2 s later
    assert ControlCycle(paper_arm, og, cg, None, DT, torque_limit=0.5).torque_limit.tolist() == [0.5, 0.5]
    for bad in ([1.0, -1.0], 0.0, -0.5, [1.0, 2.0, 3.0], [1.0, np.nan]):
        with pytest.raises(nsmo.InputError, match="torque_limit"):
            ControlCycle(paper_arm, og, cg, None, DT, torque_limit=bad)


def test_gains_and_parameters_that_do_not_fit_are_refused(paper_arm):
    og = nsmo.design_observer(paper_arm, DT)
    cg = nsmo.design_controller(paper_arm, og)
    for dt in (1.0, 0.05):      # gains designed for 1 ms: the controller's −40 rad/s pole needs dt ≤ 12.5 ms
        with pytest.raises(nsmo.DesignError, match=r"controller's fastest pole, 40 rad/s, needs dt <= 0.0125 s"):
            ControlCycle(paper_arm, og, cg, None, dt)
    slow = nsmo.design_controller(paper_arm, og, poles=(-2.0, -4.0))
    with pytest.raises(nsmo.DesignError, match=r"observer gains 'recommended\(w=110\)' \(bandwidth 110 rad/s\) need dt "
                                               r"<= 0.009091 s, not 0.05 s"):       # ω dt ≤ 1
        ControlCycle(paper_arm, og, slow, None, 0.05)
    with pytest.raises(nsmo.InputError, match="ProtectionParams for 3 joints on the 2-joint robot"):
        ControlCycle(paper_arm, og, cg, ProtectionParams(n=3), DT)
    with pytest.raises(nsmo.ConfigError, match="'k' = 'abc'"):
        ProtectionParams(n=2, k="abc")
    ctl = nsmo.SlidingModeController(paper_arm, cg, DT)
    with pytest.raises(nsmo.InputError, match="estimate: expected the observer's Estimate"):
        ctl.update(0.0, np.zeros(4), np.zeros(4), None, np.zeros(2))
    cycle = ControlCycle(paper_arm, og, cg, None, DT)
    with pytest.raises(nsmo.InputError, match="y: expected a real vector"):
        cycle.step(np.array([0.1 + 1j, 0.0]), np.zeros(2), np.zeros(2), np.zeros(2))


def test_an_encoder_glitch_is_a_sensor_fault_not_a_collision(paper_arm):
    """A 1-sample 100 rad glitch: rejected, τ̂_d moves less than its noise, no flag, no torque beyond the limits.
    Ten in a row: a sensor fault on that joint, which clears when the readings are back."""
    og = nsmo.design_observer(paper_arm, DT)
    cg = nsmo.design_controller(paper_arm, og)
    pp = ProtectionParams(n=2, strategy=0, tau_s=[0.5, 0.5])
    runs = {}
    for glitch in (0, 1, 10):
        cycle = ControlCycle(paper_arm, og, cg, pp, DT)
        plant = Plant(paper_arm, DT, substeps=2)
        tau, faults, worst, flags = [], [], 0.0, False
        for k in range(700):
            qd, vd, ad = _reference(k * DT, 2)
            y = quantize(plant.q, 2**16)
            if 300 <= k < 300 + glitch:
                y = y + np.array([100.0, 0.0])
            u = cycle.step(y, qd, vd, ad)
            worst = max(worst, np.abs(u).max())
            flags = flags or bool(cycle.protection.flagger.any and k > 100)
            tau.append(cycle.estimate.tau_d.copy())
            faults.append(cycle.sensor_fault.copy())
            plant.step(u)
        runs[glitch] = (np.array(tau), np.array(faults), worst, flags, cycle.observer.rejected.copy())
    base = runs[0][0]
    noise = base[150:290].std(axis=0).max()
    for glitch in (1, 10):
        tau, faults, worst, flags, rejected = runs[glitch]
        assert np.abs(tau[300:300 + glitch + 5] - base[300:300 + glitch + 5]).max() < max(noise, 0.02) + 0.05
        assert worst <= 10.0 and not flags
        assert rejected.tolist() == [glitch, 0]
    assert not runs[1][1].any()                                   # one glitch: no sensor fault
    f = runs[10][1]
    assert f[300 + 4, 0] and f[300 + 9, 0] and not f[:304].any() and not f[310:, 0].any() and not f[:, 1].any()


def test_reset_forgets_the_past(paper_arm):
    """After 400 periods through a reaction, reset() and the same inputs from the start give the torques of a fresh
    cycle, bit for bit (observer, controller integral, flags, bounds and u_{k−1} all restarted)."""
    og = nsmo.design_observer(paper_arm, DT)
    cg = nsmo.design_controller(paper_arm, og)
    pp = ProtectionParams(n=2, strategy=2, tau_s=[0.5, 0.5])

    def drive(cycle, steps):
        plant = Plant(paper_arm, DT, substeps=2)
        env = Environment(paper_arm, [TorqueEvent("push", 0.1, 0.3, np.array([3.0, 0.0]), shape="pulse")])
        out, modes = [], set()
        for k in range(steps):
            env.discrete_update(k * DT, DT, plant.q, plant.v)
            u = cycle.step(quantize(plant.q, 2**16), *_reference(k * DT, 2))
            out.append(u.copy())
            modes.add(cycle.reference.mode)
            plant.step(u, env)
        assert modes == {"track", "react", "return"}
        return np.array(out)

    used = ControlCycle(paper_arm, og, cg, pp, DT)
    first = drive(used, 400)
    used.reset()
    np.testing.assert_array_equal(drive(used, 400), first)
    np.testing.assert_array_equal(first, drive(ControlCycle(paper_arm, og, cg, pp, DT), 400))


def test_saturation_kernel_at_and_beyond_the_limit():
    """saturate_step: u beyond ±lim is clipped and that period's increment of the eq. (24) integral taken back (both
    rows of the joint); u exactly at ±lim is not saturation (nothing taken back)."""
    from nsmo.control import _kernels

    n = 2
    V = np.zeros((9, 2 * n))
    V[0] = [1.0, 2.0, 3.0, 4.0]
    V[8] = [0.1, 0.2, 0.3, 0.4]
    out = np.empty(n)
    assert not _kernels.saturate_step(np.array([-5.0, 5.0]), np.array([5.0, 5.0]), V, out)
    assert out.tolist() == [-5.0, 5.0] and V[0].tolist() == [1.0, 2.0, 3.0, 4.0]
    assert _kernels.saturate_step(np.array([-7.0, 1.0]), np.array([5.0, 5.0]), V, out)
    assert out.tolist() == [-5.0, 1.0]
    np.testing.assert_allclose(V[0], [0.9, 2.0, 2.7, 4.0])


def _stepped_commands(robot, rate, plant_steps=800):
    """A cycle closed around its plant holding a pose, then asked for a 0.1 rad step on every joint at 50 ms."""
    dt = 1e-3
    og = nsmo.design_observer(robot, dt)
    cycle = ControlCycle(robot, og, nsmo.design_controller(robot, og), None, dt, torque_rate_limit=rate)
    q0 = robot.neutral()
    plant = Plant(robot, dt, substeps=2, q0=q0)
    z, us = np.zeros(robot.n), []
    for k in range(plant_steps):
        q_d = q0 + (0.1 if k >= 50 else 0.0)
        us.append(cycle.step(quantize(plant.q, 2**16), q_d, z, z).copy())
        plant.step(us[-1])
    return np.array(us), plant


def test_the_torque_rate_limit_holds_from_the_second_command_on(paper_arm):
    rate = 200.0                                                      # N m/s: 0.2 N m per period
    free, _ = _stepped_commands(paper_arm, None)
    held, plant = _stepped_commands(paper_arm, rate)
    assert np.abs(np.diff(free, axis=0)).max() > 5 * rate * 1e-3      # the step asks for more than the limit gives
    assert np.abs(np.diff(held, axis=0)).max() <= rate * 1e-3 + 1e-12
    assert np.abs(plant.q - (paper_arm.neutral() + 0.1)).max() < 0.005  # and it still gets there (anti-windup)


def test_reset_with_the_acting_torque_limits_the_first_command_too(ur5):
    """An arm's interface that ramps from the torque acting when the cycle takes over (the gravity torque an arm that
    carries its weight adds): ``reset(u_prev=...)`` makes the first command's change rate-limited from it as well,
    where without it the first command is whatever the law asks (here tens of N m away)."""
    dt, rate = 1e-3, 1000.0
    og = nsmo.design_observer(ur5, dt)
    cg = nsmo.design_controller(ur5, og)
    q = ur5.neutral() + 0.3
    z, g = np.zeros(ur5.n), ur5.gravity(q)
    free = ControlCycle(ur5, og, cg, None, dt, torque_rate_limit=rate)
    assert np.abs(free.step(q, q, z, z) - z).max() > 10.0                # the first command, from zero: unlimited
    cycle = ControlCycle(ur5, og, cg, None, dt, torque_rate_limit=rate)
    cycle.reset(u_prev=np.zeros(ur5.n))
    assert np.abs(cycle.step(q, q, z, z)).max() <= rate * dt + 1e-12     # from zero: one period's change
    cycle.reset(u_prev=g)
    u = cycle.step(q, q, z, z)
    assert np.abs(u - g).max() <= rate * dt + 1e-12 and np.abs(u).max() > 10.0   # from the weight's torque
    with pytest.raises(nsmo.InputError, match="u_prev"):
        cycle.reset(u_prev=[1.0, float("nan")])


def test_a_bad_torque_rate_limit_is_named(paper_arm):
    og = nsmo.design_observer(paper_arm, 1e-3)
    cg = nsmo.design_controller(paper_arm, og)
    for bad in (0.0, -1.0, [1.0, float("nan")], [1.0, 2.0, 3.0]):
        with pytest.raises(nsmo.InputError, match="torque_rate_limit"):
            ControlCycle(paper_arm, og, cg, None, 1e-3, torque_rate_limit=bad)
