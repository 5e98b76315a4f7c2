"""Protection: eq. (36) bounds, Table I, eq. (39), flags, smooth return."""

import numpy as np
import pytest

import nsmo
from nsmo.control.protection import (
    DisturbanceFlag,
    Protection,
    ProtectionParams,
    saturate,
    strategy1_bounds,
    table1,
    yield_velocity,
)
from nsmo.estimation.observer import Estimate


def test_strategy1_bounds_by_hand():
    tau = np.array([0.5, -2.0])
    b = strategy1_bounds(tau, np.array([2.0, 4.0]), np.array([2.0, 1.1]))
    np.testing.assert_allclose(b, [2.0 * np.exp(-1.0), 4.0 * np.exp(-2.2)], rtol=1e-14)
    np.testing.assert_allclose(b, [0.7357588823, 0.4432126334], rtol=1e-9)
    u = np.array([3.0, -0.1])
    np.testing.assert_allclose(saturate(u, b), [0.7357588823, -0.1], rtol=1e-9)
    np.testing.assert_allclose(saturate(np.array([-5.0, -5.0]), b), -b)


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
    ls, ks, labels = table1(np.array([phi * 0.3]), np.array([tau * 1.7]), np.array([v * 0.4]), np.array([2.5]))
    assert ls[0] == l_s
    assert ks[0] == k_sign * 2.5
    assert labels[0] == label


def test_yield_velocity_eq39():
    tau, v = np.array([1.4, -3.0]), np.array([0.5, 0.2])
    ls, ks, _ = table1(np.ones(2), tau, v, np.array([1.0, 1.0]))
    out = yield_velocity(tau, v, ls, ks, np.array([0.9, 1.9]))
    np.testing.assert_allclose(out, [0.5 * np.exp(0.5), -0.2 * np.exp(-1.1)], rtol=1e-12)
    assert np.sign(out[1]) == np.sign(tau[1])  # the arm yields along the disturbance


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


def _est(tau, v, q=None):
    n = len(tau)
    return Estimate(q=np.zeros(n) if q is None else q, v=np.asarray(v, float), tau_d=np.asarray(tau, float),
                    f_d=np.zeros(n), s=np.zeros(n))


def test_strategy2_reference_and_remark1():
    p = ProtectionParams(n=2, strategy=2, phi_p=[1, 1], delta_t=0.05)
    prot = Protection(p, 1e-3)
    q = np.array([0.2, -0.1])
    out = prot.reference(0.0, np.zeros(2), np.ones(2), np.zeros(2), q, _est([1.5, 0.1], [0.4, 0.0005]))
    assert out.mode == "react" and out.flags.tolist() == [True, False]
    vy = 0.4 * np.exp(1.5 - 0.9)
    np.testing.assert_allclose(out.v_d, [vy, 0.0])
    np.testing.assert_allclose(out.q_d, q + 0.05 * np.array([vy, 0.0]))   # eq. (38)
    # Remark 1: a flagged joint at rest holds (Strategy 1).
    out = prot.reference(0.001, np.zeros(2), np.ones(2), np.zeros(2), q, _est([1.5, 0.1], [0.0, 0.0]))
    np.testing.assert_allclose(out.v_d, 0.0)
    np.testing.assert_allclose(out.q_d, q)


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
        out = prot.reference(t, *ref(t), q_arm, est)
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
