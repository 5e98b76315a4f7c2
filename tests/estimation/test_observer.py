"""Sliding mode observer: convergence to a constant disturbance, accuracy targets, bad input, guards."""

import numpy as np
import pytest

import nsmo
from nsmo.design import ObserverGains, design_observer
from nsmo.estimation.observer import SlidingModeObserver, discretize_foh
from nsmo.sim import drive_open_loop

DT = 1e-3


def paper_reference(t):
    w1, w2 = np.pi / 5, np.pi / 4
    return np.array([0.8 * np.sin(w1 * t), 1.5 * np.sin(w2 * t)]), np.array([0.8 * w1 * np.cos(w1 * t), 1.5 * w2 * np.cos(w2 * t)])


def step_and_pulse(t):
    d = np.zeros(2)
    if 1.5 <= t < 4.0:
        d += [1.5, -1.0]
    if 5.0 <= t < 5.1:
        d[0] += 2.0
    return d


@pytest.fixture(scope="module")
def recommended_log():
    robot = nsmo.load_robot("paper_2dof")
    obs = SlidingModeObserver(robot, design_observer(robot, DT), DT)
    return drive_open_loop(robot, obs, step_and_pulse, 5.6, reference=paper_reference)


def test_recommended_meets_accuracy_targets(recommended_log):
    L = recommended_log
    t, dh = L["t"], L["dh"]
    steady = (t > 3.0) & (t < 4.0)
    err = np.abs(dh[steady].mean(0) - [1.5, -1.0]) / [1.5, 1.0]
    assert np.all(err <= 0.02)                                   # steady-state error ≤ 2 %
    quiet = (t > 0.5) & (t < 1.5) | (t > 4.5) & (t < 5.0)
    assert np.all(dh[quiet].std(0) <= 0.03)                      # quiet-time std ≤ 0.03 N m
    on = np.searchsorted(t, 5.0)
    latency = (np.argmax(dh[on:, 0] >= 1.0)) * DT
    assert 0.005 < latency <= 0.030                               # half-pulse latency ≤ 30 ms
    assert np.all(np.sqrt(((L["vh"] - L["v"])[t > 0.5] ** 2).mean(0)) <= 0.02)   # velocity RMS


def steady_state_fraction(gains, i=0):
    """Fraction of a constant f_d that the observer recovers with its switching term in the linear regime.

    Per joint, with L2' = L2 − L3/φ and the boundary layer acting as the gain φρH/ε on e_q,
    the steady state of the error dynamics gives f̂/f = 1 − φL2' / (φL2' + L3 + φρH/ε).
    """
    phi, L, n = gains.Phi[i, i], gains.L, gains.n
    L2p = L[n + i, i] - L[2 * n + i, i] / phi
    sw = phi * gains.rho[i] * gains.H[i, i] / gains.boundary_layer
    return 1 - phi * L2p / (phi * L2p + L[2 * n + i, i] + sw)


@pytest.mark.parametrize("gains", [
    ObserverGains.paper(switching="sat", boundary_layer=5e-5),
    ObserverGains.paper(switching="sat", boundary_layer=5e-5, substeps=4),   # same steady state, finer steps
    design_observer(nsmo.load_robot("paper_2dof"), DT, boundary_layer=1.0),
])
def test_constant_disturbance_steady_state_matches_theory(gains):
    """With exact encoders the estimate settles where the linear error dynamics put it.

    For the paper's gains that is only 57 % of the disturbance (Φ = 36 is large); for the
    recommended design 99.4 % (see docs/reproduction.md).
    """
    robot = nsmo.load_robot("paper_2dof")
    obs = SlidingModeObserver(robot, gains, DT)
    dist = lambda t: np.array([0.8, -0.5]) * (t >= 0.3)  # noqa: E731
    L = drive_open_loop(robot, obs, dist, 2.0, counts_per_rev=None)
    late = L["t"] > 1.5
    frac = [steady_state_fraction(gains, i) for i in range(2)]
    np.testing.assert_allclose(L["dh"][late].mean(0), np.array([0.8, -0.5]) * frac, rtol=2e-3)
    assert 0.5 < frac[0] < 0.6 or frac[0] > 0.99


def test_n_joint_observer_on_ur5():
    robot = nsmo.load_robot("ur5")
    obs = SlidingModeObserver(robot, design_observer(robot, DT), DT)
    tau = np.array([0.0, 4.0, -3.0, 1.0, 0.0, 0.5])
    q0 = np.array([0.0, -1.2, 1.0, -1.0, 0.5, 0.3])
    L = drive_open_loop(robot, obs, lambda t: tau * (t >= 0.5), 2.0, reference=lambda t: (q0, np.zeros(6)))
    late = L["t"] > 1.5
    err = np.abs(L["dh"][late].mean(0) - tau)
    assert np.all(err <= 0.02 * np.abs(tau) + 0.02)


def test_update_semantics_and_reset(paper_arm):
    obs = SlidingModeObserver(paper_arm, design_observer(paper_arm, DT), DT)
    assert not obs.initialized
    est = obs.update([0.1, 0.2], [0.0, 0.0])  # first call starts at x̂ = [q; 0; 0]
    np.testing.assert_array_equal(est.q, [0.1, 0.2])
    np.testing.assert_array_equal(est.v, 0.0)
    np.testing.assert_array_equal(est.tau_d, 0.0)
    obs.update([0.1001, 0.2], [1.0, 0.0])
    assert obs.state[2] != 0.0
    est = obs.reset([0.0, 0.0])
    np.testing.assert_array_equal(obs.state, 0.0)


def test_bad_measurement_leaves_state(paper_arm):
    obs = SlidingModeObserver(paper_arm, ObserverGains.paper(), DT)
    obs.update([0.1, 0.2], [0, 0])
    obs.update([0.1002, 0.2], [0.3, 0])
    before = obs.state
    for q, u, match in [
        ([np.nan, 0.2], [0, 0], r"q: contains NaN or inf at index \[0\]"),
        ([0.1, 0.2, 0.3], [0, 0], r"q: expected shape \(2,\), got shape \(3,\)"),
        ([0.1, 0.2], [0, np.inf], r"u_prev: contains NaN or inf at index \[1\]"),
        ([0.1, 0.2], [0], r"u_prev: expected shape \(2,\)"),
    ]:
        with pytest.raises(nsmo.InputError, match=match):
            obs.update(q, u)
        np.testing.assert_array_equal(obs.state, before)


@pytest.mark.parametrize("gains", [ObserverGains.paper(), ObserverGains.paper(switching="tanh", boundary_layer=1e-4)])
def test_no_divergence_on_absurd_finite_input(paper_arm, gains, rng):
    obs = SlidingModeObserver(paper_arm, gains, DT)
    obs.update([0, 0], [0, 0])
    for k in range(3000):
        q = rng.uniform(-1e3, 1e3, 2) if k % 7 == 0 else rng.normal(size=2)
        u = rng.uniform(-1e12, 1e12, 2)
        est = obs.update(q, u)
        assert np.isfinite(est.q).all() and np.isfinite(est.v).all() and np.isfinite(est.tau_d).all()


def test_as_printed_gains_are_refused_unless_allowed(paper_arm):
    with pytest.raises(nsmo.DesignError, match="positive definite"):
        SlidingModeObserver(paper_arm, ObserverGains.paper(as_printed=True), DT)
    obs = SlidingModeObserver(paper_arm, ObserverGains.paper(as_printed=True), DT, allow_unstable=True)
    assert np.max(obs.poles.real) > 35


def test_wrong_size_gains(panda):
    with pytest.raises(nsmo.InputError, match=r"gains.Phi: expected shape \(7, 7\)"):
        SlidingModeObserver(panda, ObserverGains.paper(), DT)


def test_foh_discretization_is_exact():
    """x' = a x + b w with w linear in t: compare with the closed form."""
    a, b, h = -3.0, 2.0, 0.05
    Phi, G0, G1 = discretize_foh(np.array([[a]]), np.array([[b]]), h)
    x0, w0, w1 = 0.7, 1.3, -0.4
    r = (w1 - w0) / h
    # x(h) = e^{ah} x0 + b w0 (e^{ah} − 1)/a + b r (e^{ah} − 1 − a h)/a²
    e = np.exp(a * h)
    exact = e * x0 + b * w0 * (e - 1) / a + b * r * (e - 1 - a * h) / a**2
    assert (Phi[0, 0] * x0 + G0[0, 0] * w0 + G1[0, 0] * (w1 - w0)) == pytest.approx(exact, rel=1e-12)


def _exact_run(robot, duration=2.0, substeps=1):
    """The observer on exact encoders of an arm moving along a sinusoid, no disturbance (plant = model)."""
    w = np.linspace(np.pi / 5, np.pi / 4, robot.n)
    q0 = robot.neutral()
    ref = lambda t: (q0 + 0.8 * np.sin(w * t), 0.8 * w * np.cos(w * t))  # noqa: E731
    obs = SlidingModeObserver(robot, design_observer(robot, DT, substeps=substeps), DT)
    L = drive_open_loop(robot, obs, lambda t: np.zeros(robot.n), duration, reference=ref, counts_per_rev=None)
    return L, L["t"] > 0.5


@pytest.mark.parametrize("name, substeps", [("paper_2dof", 1), ("paper_2dof", 4), ("ur5", 2)])
def test_on_exact_encoders_the_estimate_follows_the_arm(name, substeps):
    """With y = q exactly, q̂ → q and q̂̇ → q̇ (the error dynamics are Hurwitz and nothing drives them but the
    discretization): to 1e-5 rad and 1e-4 rad/s. A first-order hold shifted by one sub-step, or a y_a taken from
    the wrong end of the period, puts q̂ a sample's motion (~1 mrad) off."""
    L, late = _exact_run(nsmo.load_robot(name), substeps=substeps)
    assert np.abs(L["qh"] - L["q"])[late].max() < 1e-5
    assert np.abs(L["vh"] - L["v"])[late].max() < 1e-4
    assert np.abs(L["dh"])[late].max() < 0.01


def test_friction_in_the_model_is_not_a_disturbance(paper_arm):
    """g(x̂, u) = M⁻¹(u − C q̂̇ − G − F(q̂̇)): with F_v = 2 N m s/rad and F_c = 1.5 N m in the model (and the plant),
    the friction torque (up to 3.9 N m here) is explained, τ̂_d stays < 0.05 N m. With u + F it would read 2F."""
    robot = paper_arm.modified(viscous=[2.0, 2.0], coulomb=[1.5, 1.5])
    L, late = _exact_run(robot)
    assert np.abs(robot.friction(L["v"][late][0])).max() > 1.0            # friction really acts
    assert np.abs(L["dh"])[late].max() < 0.05


def test_s_is_this_samples_switching_variable(paper_arm):
    """Estimate.s = H (q̂ − q) of the returned q̂ and this sample's q (eq. 15), not the last sub-step's."""
    g = design_observer(paper_arm, DT, substeps=3)
    obs = SlidingModeObserver(paper_arm, g, DT)
    obs.update([0.1, 0.2], [0.0, 0.0])
    for k in range(1, 30):
        y = np.array([0.1 + 1e-3 * k, 0.2 - 2e-3 * k])
        est = obs.update(y, [0.5, -0.2])
        np.testing.assert_allclose(est.s, g.H @ (est.q - y), rtol=1e-12, atol=1e-18)
    assert np.abs(est.s).max() > 1e-7


def test_the_guards_clip_what_their_docstring_says(paper_arm):
    """u beyond u_guard acts as u_guard (default 10× the 10 N m effort limit); no guard: the estimate is thrown."""
    g = design_observer(paper_arm, DT)
    obs = {k: SlidingModeObserver(paper_arm, g, DT, **kw) for k, kw in
           (("guarded", {}), ("at_guard", {}), ("none", dict(u_guard=np.inf)), ("tight", dict(u_guard=[5.0, 1e9])))}
    for o in obs.values():
        o.update([0.0, 0.0], [0.0, 0.0])
    big = np.array([1e6, -1e6])
    est = {k: o.update([0.0, 0.0], {"at_guard": [100.0, -100.0], "tight": [5.0, -1e6]}.get(k, big))
           for k, o in obs.items()}
    np.testing.assert_array_equal(est["guarded"].v, est["at_guard"].v)
    assert np.abs(est["none"].v).max() > 1e3 * np.abs(est["guarded"].v).max()
    tight = SlidingModeObserver(paper_arm, g, DT, u_guard=[5.0, 1e9])
    tight.update([0.0, 0.0], [0.0, 0.0])
    np.testing.assert_array_equal(tight.update([0.0, 0.0], [7.0, -1e6]).v, est["tight"].v)
    for kw, match in ((dict(v_guard=-1.0), "v_guard"), (dict(u_guard=np.nan), "u_guard"), (dict(u_guard=[1.0]), "u_guard"),
                      (dict(v_guard="fast"), "v_guard"), (dict(u_guard=0.0), "u_guard")):
        with pytest.raises(nsmo.InputError, match=match + ": expected a positive guard"):
            SlidingModeObserver(paper_arm, g, DT, **kw)


def test_each_joint_takes_its_own_coulomb_smoothing(paper_arm):
    """g's torque argument u − F(q̂̇) with F_c,i tanh(q̂̇_i / v_c,i), each joint's own v_c: the robot's F."""
    from nsmo.estimation import _kernels

    robot = paper_arm.modified(viscous=[0.3, 0.2], coulomb=[0.4, 0.1], coulomb_velocity=[0.05, 0.7])
    obs = SlidingModeObserver(robot, design_observer(robot, DT), DT)
    obs.update([0.1, 0.2], [0.0, 0.0])
    v, u = np.array([0.03, -0.4]), np.array([1.0, -2.0])
    obs._X[0, 2:4] = v                                              # q̂̇ (x̂ = [q̂; q̂̇; f̂_d])
    assert _kernels.smo_begin(obs._V, obs._X, np.array([0.1, 0.2]), u)
    np.testing.assert_allclose(obs._V[6], u - robot.friction(v), rtol=1e-14)
    assert abs(robot.friction(v)[0] - paper_arm.modified(viscous=[0.3, 0.2], coulomb=[0.4, 0.1]).friction(v)[0]) > 0.1


def test_kernels_guard_velocity_torque_and_g():
    """The observer kernels against the module docstring, one joint: the velocity fed to g is clipped to v_guard and
    F(v) = F_v v + F_c tanh(v/v_c) taken off the clipped u; g is clipped to ±G_GUARD; y_a = y0 + k Δy (first-order
    hold) and u_s = −ρ σ(H (q̂ − y_a)/ε)."""
    from nsmo.estimation import _kernels
    from nsmo.estimation.observer import G_GUARD

    K = _kernels
    V, X = np.zeros((K.V_H + 1, 1)), np.zeros((K.X_W + 3, 7))
    V[0], V[1], V[2], V[3], V[4] = 0.5, 20.0, 2.0, 1.5, 3.0          # v_guard, u_guard, F_v, F_c, ρ
    V[K.V_H] = 2.0                                                    # H
    X[K.X_SCALARS, K.S_INV_EPS], X[K.X_SCALARS, K.S_G_GUARD] = 1 / 0.01, G_GUARD   # 1/ε, g guard
    X[K.X_INV_CV, 0] = 1 / 0.1                                        # the joint's 1/v_c
    X[K.X_SCALARS, K.S_KIND] = 1                                      # sat
    X[0, :3] = [0.2, -4.0, 0.0]                                       # q̂̇ below −v_guard: clipped to −0.5
    assert _kernels.smo_begin(V, X, np.array([0.1]), np.array([-50.0]))
    assert V[5, 0] == -0.5 and V[14, 0] == -20.0
    X[0, :3] = [0.2, 4.0, 0.0]                                        # q̂, q̂̇ (beyond the guard), f̂_d
    V[9] = 0.1
    assert _kernels.smo_begin(V, X, np.array([0.3]), np.array([50.0]))
    assert V[8, 0] == 0.1 and V[9, 0] == 0.3 and V[14, 0] == 20.0     # y shifted in, u clipped to u_guard
    assert V[5, 0] == 0.5                                             # q̂̇ clipped to v_guard
    assert V[6, 0] == pytest.approx(20.0 - 2.0 * 0.5 - 1.5 * np.tanh(0.5 / 0.1), rel=1e-14)
    # W = 0 (x⁺ = 0): only the work vector X[2] is read
    for k, sub in ((0, 4), (2, 4)):
        X[K.X_SCALARS, K.S_SUB] = sub
        _kernels.smo_update(V, X, np.array([-3e9]), np.eye(1), k)
        dy = (0.3 - 0.1) / sub
        ya = 0.1 + k * dy
        assert X[2, 3] == pytest.approx(ya, rel=1e-14) and X[2, 4] == pytest.approx(dy, rel=1e-14)
        assert X[2, 5] == -G_GUARD
        s = 2.0 * ((0.2 if k == 0 else 0.0) - ya)                      # q̂ is 0 after the first (zero-W) update
        assert X[2, 6] == pytest.approx(-3.0 * np.clip(s / 0.01, -1, 1), rel=1e-14)


def test_a_diverged_observer_keeps_a_finite_estimate(paper_arm):
    """The paper's printed Φ = −36 I diverges (allowed only with allow_unstable): the error names it, and both the
    state and the estimate the control cycle reads are left at the last finite values."""
    obs = SlidingModeObserver(paper_arm, ObserverGains.paper(as_printed=True), DT, allow_unstable=True, gate=False)
    obs.update([0.0, 0.0], [0.0, 0.0])
    with pytest.raises(nsmo.NsmoError, match="observer diverged"):
        for k in range(100_000):
            before = obs.state
            obs.update([1.0, -1.0], [0.0, 0.0])
    assert k > 10
    est = obs.estimate
    np.testing.assert_array_equal(obs.state, before)         # one sub-step: its start is the state before the update
    assert np.isfinite(obs.state).all()
    for x in est:
        assert np.isfinite(x).all()
    np.testing.assert_array_equal(est.q, obs.state[:2])
    np.testing.assert_array_equal(est.f_d, obs.state[4:])


def test_a_thrown_estimate_relocks_onto_a_steady_reading(paper_arm, rng):
    """After 3 s of absurd input the estimate is far from the arm; a steady reading then re-locks it within
    relock_after (50 ms), instead of every later reading being rejected as a glitch."""
    obs = SlidingModeObserver(paper_arm, design_observer(paper_arm, DT), DT)
    obs.update([0, 0], [0, 0])
    for k in range(3000):
        obs.update(rng.uniform(-1e3, 1e3, 2) if k % 7 == 0 else rng.normal(size=2), rng.uniform(-1e12, 1e12, 2))
    assert obs.sensor_fault.all()
    q = np.array([0.1, 0.2])
    for k in range(60):
        est = obs.update(q, [0.0, 0.0])
    assert not obs.sensor_fault.any() and obs.relocked.tolist() == [1, 1]
    for _ in range(500):
        est = obs.update(q, [0.0, 0.0])
    np.testing.assert_allclose(est.q, q, atol=1e-6)
    assert np.abs(est.tau_d).max() < 0.01


def test_default_gate_and_guards_are_the_documented_formulas():
    """gate = 2 v_max dt + 5 mm, v_guard = 10 v_max, u_guard = 10 τ_max (UR5: v_max 3.15/3.2 rad/s, τ_max 150/28 N m)."""
    ur5 = nsmo.load_robot("ur5")
    obs = SlidingModeObserver(ur5, design_observer(ur5, DT), DT)
    np.testing.assert_allclose(obs.gate, 2 * ur5.v_max * DT + 0.005, rtol=1e-15)
    np.testing.assert_allclose(obs.gate[:2], 0.0113, rtol=1e-12)
    np.testing.assert_array_equal(obs.v_guard, 10 * ur5.v_max)
    np.testing.assert_array_equal(obs.u_guard, [1500.0] * 3 + [280.0] * 3)
    custom = SlidingModeObserver(ur5, design_observer(ur5, DT), DT, gate=0.1, v_guard=7.0, u_guard=np.arange(1.0, 7.0))
    assert custom.gate.tolist() == [0.1] * 6 and custom.v_guard.tolist() == [7.0] * 6
    assert custom.u_guard.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    for kw, match in ((dict(gate=-1.0), "gate"), (dict(gate=[0.1, 0.2]), "gate"), (dict(u_guard=np.ones(7)), "u_guard"),
                      (dict(fault_after=0), "fault_after"), (dict(fault_after=2.5), "fault_after"),
                      (dict(fault_after=True), "fault_after"), (dict(relock_after=0.0), "relock_after")):
        with pytest.raises(nsmo.InputError, match=match):
            SlidingModeObserver(ur5, design_observer(ur5, DT), DT, **kw)


def test_the_fault_count_restarts_at_reset(paper_arm):
    """Right after reset, a glitch is the first rejection: counted once, a sensor fault on the 5th in a row."""
    obs = SlidingModeObserver(paper_arm, design_observer(paper_arm, DT), DT)
    obs.update([0.0, 0.0], [0.0, 0.0])
    for _ in range(7):
        obs.update([50.0, 0.0], [0.0, 0.0])
    obs.reset([0.0, 0.0])
    faults = []
    for k in range(5):
        obs.update([50.0, 0.0], [0.0, 0.0])
        faults.append(bool(obs.sensor_fault[0]))
        if k == 0:
            assert obs.rejected[0] == 8
    assert faults == [False, False, False, False, True]
