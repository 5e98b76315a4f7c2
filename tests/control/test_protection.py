"""Protection: eq. (36) bounds, Table I, eq. (39), flags, smooth return."""

import numpy as np
import pytest

import nsmo
from nsmo.control import Protection
from nsmo.detect import DisturbanceFlag, ProtectionParams
from nsmo.estimation.observer import Estimate


def _always(**kw):
    p = ProtectionParams(n=2, strategy=1, bounds="always", **kw)
    return Protection(p, 1e-3)


def test_strategy1_bounds_by_hand():
    """Eq. (36): u_δ = δ e^{−|k τ̂|} = [2 e^{−1}, 4 e^{−2.2}] = [0.7358, 0.4432]; eq. (35) clips u to ±u_δ."""
    prot = _always(delta=[2.0, 4.0], k=[2.0, 1.1])
    est = _est([0.5, -2.0], [0.0, 0.0])
    np.testing.assert_allclose(prot.limit(np.array([3.0, -0.1]), est, np.zeros(2, bool)), [0.7357588823, -0.1], rtol=1e-9)
    np.testing.assert_allclose(prot.bound, [0.7357588823, 0.4432126334], rtol=1e-9)
    np.testing.assert_allclose(prot.limit(np.array([-5.0, -5.0]), est, np.zeros(2, bool)), [-0.7357588823, -0.4432126334],
                               rtol=1e-9)


def test_bounds_are_centred_on_the_bias():
    """δ = [2, 4], k = 0 (u_δ = δ): ũ = bias + sat(u − bias) = [10 + 2, −5 − 4] = [12, −9]; with no bias sat(u) = [2, −4]."""
    prot = _always(delta=[2.0, 4.0], k=[0.0, 0.0])
    est, u, flags = _est([0.0, 0.0], [0.0, 0.0]), np.array([13.0, -9.0]), np.zeros(2, bool)
    assert prot.limit(u, est, flags, bias=np.array([10.0, -5.0])).tolist() == [12.0, -9.0]
    assert prot.limit(u, est, flags).tolist() == [2.0, -4.0]
    assert prot.limit(np.array([11.0, -3.0]), est, flags, bias=np.array([10.0, -5.0])).tolist() == [11.0, -3.0]


def test_with_a_centred_band_the_reaction_acts_on_the_excess_over_the_centre():
    """A centred band b = 2 N m (what the model gets wrong, not a contact): τ̂ = 3.5 is flagged (|3.5 − 2| > τ_s = 1)
    and eq. (36) bounds at δ e^{−|k (τ̂ − b)|} = 4 e^{−1.5}, not 4 e^{−3.5}; τ̂ = 0.5 is 1.5 below the centre, so
    Table I reads a negative disturbance: l_s = sgn(τ̂ − b) sgn(q̂̇) = −1, and eq. (39) yields at
    q̂̇ e^{|k_s|(1.5 − 1)} against the motion."""
    p = ProtectionParams(n=1, strategy=2, tau_s=1.0, b_0=2.0, delta=4.0, k=1.0, k_s=1.0, hold=0.0, hysteresis=0.0,
                         phi_p=1.0, delta_t=0.05)
    prot = Protection(p, 1e-3)
    q, z = np.zeros(1), np.zeros(1)
    est = _est([3.5], [0.2])
    out = prot.reference(q, z, z, q, est)
    assert out.flags[0] and out.labels == ["ball pushing"]
    np.testing.assert_allclose(prot.limit(np.array([10.0]), est, out.flags), [4 * np.exp(-1.5)], rtol=1e-12)
    est = _est([0.5], [0.2])
    out = prot.reference(q, z, z, q, est)
    assert out.flags[0] and out.labels == ["rope pulling"]
    np.testing.assert_allclose(out.v_d, [-0.2 * np.exp(-1.0 * (1.5 - 1.0))], rtol=1e-12)   # k_s = l_s |k_s| = −1
    assert not prot.reference(q, z, z, q, _est([2.5], [0.2])).flags[0]       # |2.5 − 2| < 1: no contact


# φ_p, τ̂, q̂̇ signs -> (l_s, k_s sign, label): Table I row by row.
TABLE_I = [
    (+1, +1, +1, 1, +1, "ball pushing"),
    (+1, +1, -1, -1, -1, "ball pushing"),
    (+1, -1, +1, -1, -1, "rope pulling"),
    (+1, -1, -1, 1, +1, "rope pulling"),
    (-1, +1, +1, 1, +1, "rope pulling"),
    (-1, +1, -1, -1, -1, "rope pulling"),
    (-1, -1, +1, -1, -1, "ball pushing"),
    (-1, -1, -1, 1, +1, "ball pushing"),
]


@pytest.mark.parametrize("phi, tau, v, l_s, k_sign, label", TABLE_I)
def test_table1_rows(phi, tau, v, l_s, k_sign, label):
    """Each row of Table I through Protection.reference: the label, and eq. (39)'s q̃̇_d = l_s q̂̇ e^{k_s (|τ̂| − τ_s)}
    with τ_s = 1, |k_s| = 2.5, |τ̂| = 1.7, |q̂̇| = 0.4: the exponent is ±1.75 with the sign of l_s."""
    p = ProtectionParams(n=1, strategy=2, tau_s=[1.0], k_s=[2.5])
    out = Protection(p, 1e-3).reference(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1),
                                        _est([tau * 1.7], [v * 0.4]), phi_p=np.array([phi * 0.3]))
    assert out.labels == [label]
    assert out.v_d[0] == pytest.approx(l_s * v * 0.4 * np.exp(k_sign * 2.5 * 0.7), rel=1e-14)


def test_yield_velocity_eq39():
    """τ̂ = [1.4, −3], q̂̇ = [0.5, 0.2], τ_s = [0.9, 1.9], |k_s| = 1: [0.5 e^{0.5}, −0.2 e^{−1.1}]; the arm yields along
    the disturbance. A huge τ̂ caps the exponent at 5: q̃̇_d = 0.5 e^5 (not e^{1e6})."""
    p = ProtectionParams(n=2, strategy=2, k_s=[1.0, 1.0])
    prot = Protection(p, 1e-3)
    out = prot.reference(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), _est([1.4, -3.0], [0.5, 0.2]))
    np.testing.assert_allclose(out.v_d, [0.5 * np.exp(0.5), -0.2 * np.exp(-1.1)], rtol=1e-12)
    np.testing.assert_allclose(out.q_d, 0.05 * out.v_d, rtol=1e-12)                  # eq. (38), Δt = 0.05 s
    out = prot.reference(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), _est([1e6, 3.0], [0.5, -0.2]))
    np.testing.assert_allclose(out.v_d, [0.5 * np.exp(5.0), 0.2 * np.exp(-1.1)], rtol=1e-12)
    # ... and never beyond the joint's velocity limit (not in the paper: against a push that does not yield, eq. (39)
    # sped a light wrist out of the physically plausible)
    capped = Protection(p, 1e-3, v_max=np.array([3.0, np.inf]))
    out = capped.reference(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), _est([1e6, 3.0], [0.5, -0.2]))
    np.testing.assert_allclose(out.v_d, [3.0, 0.2 * np.exp(-1.1)], rtol=1e-12)


def test_flag_debounce_hysteresis_hold():
    dt = 1e-3
    f = DisturbanceFlag(np.array([1.0]), dt, debounce=0.003, hysteresis=0.2, hold=0.005)
    seq = [1.2] * 3 + [1.2] + [0.9] * 10 + [0.7] * 3
    out = [bool(f.update(np.array([x]))[0]) for x in seq]
    # rises on the 4th sample above threshold (3 ms debounce), holds through 0.9 (> 0.8 release level),
    # falls at the first sample below 0.8 once held 5 ms.
    assert out[:3] == [False, False, False] and out[3]
    assert all(out[3:14])
    assert out[14] is False


@pytest.mark.parametrize("hold, want", [(0.005, [True] * 5 + [False] * 2), (0.0, [True] + [False] * 6)])
def test_flag_hold(hold, want):
    """τ_s = 1, input 1.2 then 0.5 six times (below the 0.8 release level): with a 5 ms hold the flag stays up for
    5 samples from its rise; with none it falls at once."""
    f = DisturbanceFlag(np.array([1.0]), 1e-3, hold=hold)
    assert [bool(f.update(np.array([x]))[0]) for x in [1.2] + [0.5] * 6] == want


def test_flag_debounce_counts_consecutive_samples():
    """debounce 2 ms: the flag rises on the 3rd consecutive sample above τ_s; a dip below restarts the count."""
    f = DisturbanceFlag(np.array([1.0]), 1e-3, debounce=0.002, hold=0.0)
    seq = [1.1, 1.1, 0.9, 1.1, 1.1, 1.1, 1.1]
    assert [bool(f.update(np.array([x]))[0]) for x in seq] == [False, False, False, False, False, True, True]


def test_zero_or_bad_period_is_refused():
    for make in (lambda dt: DisturbanceFlag(np.array([1.0]), dt), lambda dt: Protection(ProtectionParams(n=1), dt)):
        for dt in (0.0, -1e-3, np.nan):
            with pytest.raises(nsmo.InputError, match="dt: expected a finite positive number"):
                make(dt)


def _est(tau, v, q=None):
    n = len(tau)
    return Estimate(q=np.zeros(n) if q is None else q, v=np.asarray(v, float), tau_d=np.asarray(tau, float),
                    f_d=np.zeros(n), s=np.zeros(n))


def test_strategy2_reference_and_remark1():
    p = ProtectionParams(n=2, strategy=2, phi_p=[1, 1], delta_t=0.05)
    prot = Protection(p, 1e-3)
    q = np.array([0.2, -0.1])
    out = prot.reference(np.zeros(2), np.ones(2), np.zeros(2), q, _est([1.5, 0.1], [0.4, 0.0005]))
    assert out.mode == "react" and out.flags.tolist() == [True, False]
    vy = 0.4 * np.exp(1.5 - 0.9)
    np.testing.assert_allclose(out.v_d, [vy, 0.0])
    np.testing.assert_allclose(out.q_d, q + 0.05 * np.array([vy, 0.0]))   # eq. (38)
    # Remark 1: a flagged joint at rest holds (Strategy 1).
    out = prot.reference(np.zeros(2), np.ones(2), np.zeros(2), q, _est([1.5, 0.1], [0.0, 0.0]))
    np.testing.assert_allclose(out.v_d, 0.0)
    np.testing.assert_allclose(out.q_d, q)


def test_return_blend_starts_at_the_estimated_state():
    """The release sample's reference is the cubic Hermite blend from the *estimated* state (q̂, q̂̇), not the measured
    q, at s = dt/T: q_d + h₀₀(s) (q̂ − q_d) + h₁₀(s) T (q̂̇ − q̇_d), its velocity the blend's derivative."""
    dt, T = 1e-3, 0.5
    p = ProtectionParams(n=1, strategy=1, tau_s=[1.0], hold=0.0, hysteresis=0.0, return_time=T)
    prot = Protection(p, dt)
    q_meas, q_hat, v_hat = np.array([0.9]), np.array([0.3]), np.array([-0.2])
    qd, vd, ad = np.array([0.1]), np.array([0.4]), np.array([0.0])
    assert prot.reference(qd, vd, ad, q_meas, _est([2.0], v_hat, q=q_hat)).mode == "react"
    out = prot.reference(qd, vd, ad, q_meas, _est([0.0], v_hat, q=q_hat))
    assert out.mode == "return" and prot.released
    s = dt / T
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    d00, d10 = (6 * s**2 - 6 * s) / T, (3 * s**2 - 4 * s + 1) / T
    dq, dv = q_hat - qd, v_hat - vd
    assert out.q_d[0] == pytest.approx(qd[0] + h00 * dq[0] + h10 * T * dv[0], rel=1e-14)
    assert out.v_d[0] == pytest.approx(vd[0] + d00 * dq[0] + d10 * T * dv[0], rel=1e-14)
    dd00, dd10 = (12 * s - 6) / T**2, (6 * s - 4) / T**2                # the blend's second derivative
    assert out.a_d[0] == pytest.approx(ad[0] + dd00 * dq[0] + dd10 * T * dv[0], rel=1e-14)
    assert out.q_d[0] == pytest.approx(q_hat[0] + (v_hat[0] - vd[0]) * dt, abs=1e-5)   # ≈ one period along (q̂̇ − q̇_d)
    assert out.v_d[0] == pytest.approx(v_hat[0], abs=0.01)


def test_strategy1_keeps_the_reference_and_eq39_uses_the_moving_threshold():
    """Strategy 1 bounds the torque but keeps the nominal reference while flagged (only Strategy 2 yields); with a
    dynamic threshold τ_s(t) = 1 + |q̂̇| eq. (39) measures |τ̂| against this sample's τ_s: q̇̃_d = q̂̇ e^{|τ̂| − 1.5}.
    A quiet period's flags are read-only; the defaults for n ≠ 2 are τ_s = 1, δ = 5, k = 1."""
    qd, vd, ad = np.array([0.1]), np.array([0.4]), np.array([0.0])
    one = Protection(ProtectionParams(n=1, strategy=1, tau_s=1.0, hold=0.0), 1e-3)
    out = one.reference(qd, vd, ad, qd, _est([3.0], [0.5]))
    assert out.mode == "react" and out.flags[0] and out.q_d is qd and out.v_d is vd
    two = Protection(ProtectionParams(n=1, strategy=2, tau_s=1.0, c_v=1.0, k_s=1.0, hold=0.0, phi_p=1.0), 1e-3)
    out = two.reference(qd, vd, ad, qd, _est([3.0], [0.5]))
    np.testing.assert_allclose(out.v_d, [0.5 * np.exp(3.0 - 1.5)], rtol=1e-12)
    quiet = Protection(ProtectionParams(n=1, strategy=2), 1e-3).reference(qd, vd, ad, qd, _est([0.0], [0.0]))
    with pytest.raises(ValueError):
        quiet.flags[0] = True
    p3 = ProtectionParams(n=3)
    assert p3.tau_s.tolist() == [1.0] * 3 and p3.delta.tolist() == [5.0] * 3 and p3.k.tolist() == [1.0] * 3


def test_no_return_blend_with_return_time_zero():
    """return_time = 0: when the flag falls the reference is the nominal one at once (s = 1), bounds off."""
    p = ProtectionParams(n=1, strategy=1, tau_s=[1.0], hold=0.0, hysteresis=0.0, return_time=0.0)
    prot = Protection(p, 1e-3)
    qd, vd, ad = np.array([0.1]), np.array([0.4]), np.array([0.0])
    assert prot.reference(qd, vd, ad, qd, _est([2.0], [0.1])).mode == "react"
    out = prot.reference(qd, vd, ad, qd, _est([0.0], [0.1]))
    assert out.mode == "track" and prot.released and out.q_d is qd and prot.mode == "track"


def test_strategy0_flags_only_and_reset():
    """Strategy 0 raises the flags and labels but changes neither the reference nor the torque; reset() puts a
    reacting protection back to tracking with no bound."""
    q = np.zeros(2)
    off = Protection(ProtectionParams(n=2, strategy=0), 1e-3)
    out = off.reference(q + 0.1, q + 0.2, q + 0.3, q, _est([5.0, 0.0], [0.3, 0.0]))
    assert out.flags.tolist() == [True, False] and out.labels == ["ball pushing", None] and out.mode == "track"
    assert out.q_d.tolist() == [0.1, 0.1] and out.v_d.tolist() == [0.2, 0.2]
    assert not off.bounding and off.limit(np.array([50.0, -50.0]), _est([5.0, 0.0], [0.3, 0.0]), out.flags).tolist() == [50.0, -50.0]
    on = Protection(ProtectionParams(n=2, strategy=1), 1e-3)
    out = on.reference(q, q, q, q, _est([5.0, 0.0], [0.3, 0.0]))
    on.limit(np.array([50.0, -50.0]), _est([5.0, 0.0], [0.3, 0.0]), out.flags)
    assert on.mode == "react" and np.isfinite(on.bound).all()
    on.reset()
    assert on.mode == "track" and np.isinf(on.bound).all() and not on.flagger.flags.any()
    assert on.reference(q, q, q, q, _est([0.0, 0.0], [0.0, 0.0])).mode == "track"   # no return after a reset


def test_callable_phi_p_is_asked_only_when_a_flag_is_up():
    calls = []

    def side():
        calls.append(1)
        return np.array([-1.0])

    prot = Protection(ProtectionParams(n=1, strategy=2, tau_s=[1.0]), 1e-3)
    z = np.zeros(1)
    for _ in range(3):
        prot.reference(z, z, z, z, _est([0.5], [0.2]), phi_p=side)
    assert calls == []
    out = prot.reference(z, z, z, z, _est([1.5], [0.2]), phi_p=side)
    assert calls == [1] and out.labels == ["rope pulling"]               # φ_p < 0, τ̂ > 0
    out = Protection(ProtectionParams(n=1, strategy=2, tau_s=[1.0]), 1e-3).reference(
        z, z, z, z, _est([1.5], [0.2]), phi_p=lambda: None)
    assert out.labels == ["ball pushing"]                                 # None: params.phi_p (+1)


def test_smooth_return_and_continuous_bounds():
    dt = 1e-3
    p = ProtectionParams(n=1, strategy=1, tau_s=[1.0], delta=[2.0], k=[1.0], hold=0.0, hysteresis=0.0, return_time=0.5)
    prot = Protection(p, dt, tau_max=np.array([10.0]))
    ref = lambda t: (np.array([np.sin(t)]), np.array([np.cos(t)]), np.array([-np.sin(t)]))  # noqa: E731
    qs, vs, bounds = [], [], []
    q_arm, v_arm = np.array([0.3]), np.array([-0.2])
    for k in range(1000):
        t = k * dt
        tau = [2.0] if k < 100 else [0.0]
        est = _est(tau, v_arm, q=q_arm)
        out = prot.reference(*ref(t), q_arm, est)
        prot.limit(np.array([50.0]), est, out.flags)
        qs.append(out.q_d[0]), vs.append(out.v_d[0]), bounds.append(prot.bound[0])
        if out.mode == "return":
            q_arm, v_arm = out.q_d.copy(), out.v_d.copy()   # a perfect tracker
    qs, vs, bounds = np.array(qs), np.array(vs), np.array(bounds)
    rel = 100  # release sample
    # The return starts at the arm's state, one sample into the blend (no step) ...
    assert abs(qs[rel] - 0.3) < 2e-3 and abs(vs[rel] + 0.2) < 0.02
    # ... is smooth (no step larger than a velocity bound allows) ...
    assert np.abs(np.diff(qs[rel:])).max() < 5e-3
    # ... and ends on the nominal trajectory.
    t_end = np.arange(1000) * dt
    np.testing.assert_allclose(qs[700:], np.sin(t_end[700:]), atol=1e-12)
    # Bounds: eq. (36) while flagged, then rise continuously to the effort limit, then off.
    np.testing.assert_allclose(bounds[50], 2.0 * np.exp(-2.0))
    assert np.abs(np.diff(bounds[rel:rel + 499])).max() < 0.05
    s = (np.arange(499) + 1) * dt / 0.5                # the blend's progress; τ̂ = 0 there, so u_δ = δ = 2
    np.testing.assert_allclose(bounds[rel:rel + 499], 2.0 + (10.0 - 2.0) * (3 * s**2 - 2 * s**3), rtol=1e-12)
    assert np.isinf(bounds[700])


def test_bad_protection_params():
    with pytest.raises(nsmo.ConfigError, match="key 'strategy' = 3"):
        ProtectionParams(n=2, strategy=3)
    with pytest.raises(nsmo.ConfigError, match="key 'tau_s'"):
        ProtectionParams(n=2, tau_s=[1.0, 2.0, 3.0])
    with pytest.raises(nsmo.ConfigError, match="key 'bounds' = 'sometimes'"):
        ProtectionParams(n=2, bounds="sometimes")


def test_parameters_are_checked_where_they_are_read(tmp_path):
    """Each check of ProtectionParams and of a [protection] table, by a value just outside what it accepts."""
    for kw, match in ((dict(tau_s=[1.0]), "key 'tau_s'"), (dict(tau_s=0.0), "positive thresholds"),
                      (dict(n=0), "key 'n' = 0"), (dict(n=2.5), "key 'n' = 2.5"), (dict(hysteresis=1.0), "hysteresis"),
                      (dict(phi_p="abc"), "key 'phi_p' = 'abc'"), (dict(delta_t=-0.1), "delta_t")):
        with pytest.raises(nsmo.ConfigError, match=match):
            ProtectionParams(**{"n": 2, **kw})
    f = tmp_path / "p.toml"
    f.write_text("[protection]\nstrategy = 0\nphi_p = \"geometry\"\n")
    p = ProtectionParams.from_toml(f, n=2)
    assert p.strategy == 0 and p.geometric
    for text, match in (("hysteresis = 1.5", r"p.toml: key 'protection.hysteresis' = 1.5"),
                        ('phi_p = "abc"', r"p.toml: key 'protection.phi_p' = 'abc'"),
                        ("strategy = 3", r"p.toml: key 'protection.strategy' = 3")):
        f.write_text("[protection]\n" + text + "\n")
        with pytest.raises(nsmo.ConfigError, match=match):
            ProtectionParams.from_toml(f, n=2)
    with pytest.raises(nsmo.ConfigError, match=r"s.toml: key 'protection.hysteresis' = 1.5: expected a fraction"):
        ProtectionParams.from_tables([({"hysteresis": 1.5}, "s.toml")], n=2)
    # the later table's key names its own file; an unknown key names the file that has it
    with pytest.raises(nsmo.ConfigError, match=r"thr.toml: key 'protection.tau_s' = -1"):
        ProtectionParams.from_tables([({"tau_s": 1.0}, "s.toml"), ({"tau_s": -1}, "thr.toml")], n=2)
    with pytest.raises(nsmo.ConfigError, match=r"s.toml: key 'protection.tau_z' = 1: expected one of the keys"):
        ProtectionParams.from_tables([({"tau_z": 1}, "s.toml")], n=2)
    for bad in (True, "1", [1, 2, 3], [1.0, float("nan")]):       # TOML types the one validator refuses
        with pytest.raises(nsmo.ConfigError, match=r"s.toml: key 'protection.tau_s'"):
            ProtectionParams.from_tables([({"tau_s": bad}, "s.toml")], n=2)


def test_protection_keys_are_the_fields_and_replace_keeps_geometry():
    """PROTECTION_KEYS are the dataclass's fields (but n, and the calibration record, which is not a key); replace()
    keeps phi_p = "geometry" and absent ceilings."""
    import dataclasses

    from nsmo.detect import PROTECTION_KEYS

    assert PROTECTION_KEYS == {f.name for f in dataclasses.fields(ProtectionParams)} - {"n", "calibrated"}
    p = ProtectionParams(n=2, phi_p="geometry", tau_s=[1.0, 2.0])
    q = p.replace(strategy=0)
    assert q.strategy == 0 and q.geometric and q.tau_s.tolist() == [1.0, 2.0] and np.isinf(q.tau_cap).all()
    assert p.strategy == 2


def test_defaults_are_the_papers_section_iv():
    """ProtectionParams(n=2): τ_s = (0.9, 1.9) N m, δ = (2, 4), k = (2, 1.1), |k_s| = 1, Δt = 0.05 s, hold 50 ms;
    the flag's own default hold is 50 ms too (a flag up at k stays up 50 samples at 1 kHz)."""
    p = ProtectionParams(n=2)
    assert p.tau_s.tolist() == [0.9, 1.9] and p.delta.tolist() == [2.0, 4.0] and p.k.tolist() == [2.0, 1.1]
    assert p.k_s.tolist() == [1.0, 1.0] and p.delta_t == 0.05 and p.hold == 0.05 and p.hysteresis == 0.2
    f = DisturbanceFlag(np.array([1.0]), 1e-3)
    up = [bool(f.update(np.array([x]))[0]) for x in [1.2] + [0.5] * 60]
    assert sum(up) == 50


def test_without_effort_limits_the_return_hands_back_up_to_ten_delta():
    """No URDF effort limit: the bounds rise during the return towards 10 δ (here 20 N m), not to infinity."""
    dt, T = 1e-3, 0.2
    p = ProtectionParams(n=1, strategy=1, tau_s=[1.0], delta=[2.0], k=[0.0], hold=0.0, hysteresis=0.0, return_time=T)
    prot = Protection(p, dt)
    z = np.zeros(1)
    out = prot.reference(z, z, z, z, _est([2.0], [0.0]))
    prot.limit(np.array([100.0]), _est([2.0], [0.0]), out.flags)
    assert prot.bound[0] == 2.0
    bounds = []
    for k in range(1, 199):
        out = prot.reference(z, z, z, z, _est([0.0], [0.0]))
        prot.limit(np.array([100.0]), _est([0.0], [0.0]), out.flags)
        bounds.append(prot.bound[0])
    s = 198 * dt / T
    assert bounds[-1] == pytest.approx(2.0 + 18.0 * (3 * s**2 - 2 * s**3), rel=1e-12) and bounds[-1] > 19.0


def test_phi_p_geometry_is_that_word_only():
    for word in ("zzz", "geometryx", "abc"):
        with pytest.raises(nsmo.ConfigError, match="s.toml: key 'protection.phi_p'"):
            ProtectionParams.from_tables([({"phi_p": word}, "s.toml")], n=2)
    assert ProtectionParams.from_tables([({"phi_p": "geometry"}, "s.toml")], n=2).geometric
