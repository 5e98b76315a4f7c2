"""The change detector beside the absolute band: it catches a fast rise far below the band, follows a slow offset,
learns an offset a push leaves, and cannot see what rises slower than its baseline (said plainly, and shown)."""

import numpy as np
import pytest

from nsmo.detect import ProtectionParams
from nsmo.detect.calibration import change_deviation
from nsmo.detect.flag import flag_record

DT = 1e-3


def _flags(pp: ProtectionParams, tau: np.ndarray) -> np.ndarray:
    z = np.zeros_like(tau)
    return flag_record(pp.flag(DT), tau, z, z, z).flags[:, 0]


def _two(**kw) -> tuple[ProtectionParams, ProtectionParams]:
    base = dict(n=1, strategy=0, tau_s=6.0, hold=0.05)
    return ProtectionParams(**base), ProtectionParams(**base, **{"tau_c": 0.5, "baseline_time": 0.3, **kw})


def test_a_fast_push_far_below_the_band_on_a_slow_offset():
    t = np.arange(0.0, 15.0, DT)
    # an offset creeping up to 3 N m in 10 s: the baseline lags it by 0.3 N m/s x 0.3 s, a fifth of tau_c
    tau = np.where(t < 10.0, 3.0 * t / 10.0, 3.0)[:, None].copy()
    push = (t >= 12.0) & (t < 12.3)
    tau[push, 0] += 2.0 * np.sin(np.pi * (t[push] - 12.0) / 0.3)        # a 2 N m push: 5 N m in all, below the band
    absolute, both = _two()
    assert not _flags(absolute, tau).any()                              # the band alone never sees it
    f = _flags(both, tau)
    assert not f[t < 12.0].any()                                         # the creeping offset: followed, no alarm
    rise = np.flatnonzero(f)[0] * DT
    assert 12.0 < rise < 12.05                                           # within 50 ms of the push's onset
    assert not f[t > 12.6].any()                                         # and down once it is over


def test_it_cannot_see_what_rises_slower_than_its_baseline():
    t = np.arange(0.0, 12.0, DT)
    # 3 N m over 5 s, a slow lean on the arm: the baseline lags it by 0.6 N m/s x 0.3 s, below tau_c = 0.5 N m
    tau = np.clip((t - 2.0) / 5.0, 0.0, 1.0)[:, None] * 3.0
    absolute, both = _two()
    assert not _flags(both, tau).any() and not _flags(absolute, tau).any()


def test_an_offset_a_push_leaves_is_learned_and_a_clamp_stays_flagged():
    t = np.arange(0.0, 10.0, DT)
    step = np.where(t >= 2.0, 1.0, 0.0)[:, None]                         # a push that leaves the arm held away
    _, both = _two(baseline_time=0.5, baseline_hold=1.0)
    f = _flags(both, step)
    assert f[(t > 2.01) & (t < 2.9)].all()                              # flagged while the baseline stands frozen
    assert not f[t > 5.0].any()                                          # then learned: no alarm for ever after
    clamp = np.where(t >= 2.0, 8.0, 0.0)[:, None]                        # above the absolute band: stays flagged
    assert _flags(both, clamp)[t > 2.01].all()


def test_the_loop_and_the_record_agree_and_calibration_sizes_it():
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 8.0, DT)
    tau = (0.3 * np.sin(0.7 * t) + 0.02 * rng.standard_normal(len(t)))[:, None]
    _, both = _two(baseline_time=0.2)
    flag = both.flag(DT)
    loop = np.array([flag.update(x).copy() for x in tau])[:, 0]
    np.testing.assert_array_equal(loop, _flags(both, tau))
    # what calibration sizes tau_c from is what the flag compares (no flag up: the baseline runs free): the gain of
    # |tau_d_hat| on the baseline's
    from types import SimpleNamespace

    probe = ProtectionParams(n=1, strategy=0, tau_s=6.0, tau_c=100.0, baseline_time=0.2)
    flag = probe.flag(DT)
    gain = []
    for x in tau:
        before = flag.baseline.copy()
        flag.update(x)
        gain.append(max(abs(x[0]) - (abs(x[0]) if np.isnan(before[0]) else before[0]), 0.0))
    est = SimpleNamespace(tau_d_hat=tau, v_hat=np.zeros_like(tau), dt=DT)
    got = change_deviation(est, probe, np.zeros_like(tau))[:, 0]
    np.testing.assert_allclose(got[500:], np.array(gain)[500:], atol=1e-12)    # armed after 0.5 s at rest
    assert np.all(got[:499] == -1.0)


def test_a_slip_that_lets_a_held_torque_go_is_not_a_push():
    """A held arm's integral action hunts against static friction: the torque it bears ramps up, then the joint
    slips and lets it go (τ̂_d falls back, or flips sign without growing); a push adds to it."""
    t = np.arange(0.0, 6.0, DT)
    tau = -np.clip((t - 0.8) / 2.0, 0, 1)[:, None] * 2.0                  # borne: a ramp to -2 N m by 2.8 s
    slip = t >= 3.0
    tau[slip, 0] = -2.0 + 3.8 * np.clip((t[slip] - 3.0) / 0.02, 0, 1)              # then it slips to +1.8 N m
    _, both = _two()
    assert not _flags(both, tau).any()
    pushed = tau.copy()
    pushed[slip, 0] = -2.0 - 1.0 * np.clip((t[slip] - 3.0) / 0.02, 0, 1)            # a push adds 1 N m to it
    f = _flags(both, pushed)
    assert not f[t < 3.0].any() and f[(t > 3.02) & (t < 3.5)].all()


def test_the_change_detector_watches_an_arm_at_rest():
    t = np.arange(0.0, 4.0, DT)
    tau = np.where(t >= 2.0, 2.0, 0.0)[:, None]                          # a 2 N m step at 2 s
    _, both = _two()
    moving = np.where(t < 2.5, 0.1, 0.0)[:, None]                          # moving until 2.5 s: not armed
    z = np.zeros_like(tau)
    f = flag_record(both.flag(DT), tau, moving, z, z).flags[:, 0]
    assert not f.any()                                                     # the step happened in motion
    f = flag_record(both.flag(DT), tau, z, moving, z).flags[:, 0]        # or the reference accelerating
    assert not f.any()
    f = flag_record(both.flag(DT), tau, z, z, z).flags[:, 0]
    assert f[(t > 2.001) & (t < 2.5)].all()                                # at rest: flagged at once


def test_change_keys_are_checked_and_written_back():
    from nsmo.errors import ConfigError

    with pytest.raises(ConfigError, match="tau_c"):
        ProtectionParams(n=2, tau_c=[0.5, -1.0])
    with pytest.raises(ConfigError, match="baseline_time"):
        ProtectionParams(n=2, tau_c=0.5, baseline_time=0.0)
    pp = ProtectionParams(n=2, tau_c=[0.5, 0.7], baseline_time=2.0)
    assert pp.change and pp.table()["tau_c"].tolist() == [0.5, 0.7] and pp.table()["baseline_time"] == 2.0
    off = ProtectionParams(n=2)
    assert not off.change and "tau_c" not in off.table() and "baseline_time" not in off.table()
    assert pp.replace(strategy=0).tau_c.tolist() == [0.5, 0.7]


def test_calibration_keeps_tau_c_at_least_a_share_of_the_band():
    """On a log that holds, moves and holds again, the quantile alone puts τ_c hundreds of times under τ_s (the held
    arm's estimate barely changes in 9 s); calibration keeps it at CHANGE_FLOOR τ_s or more and says where the floor
    binds. A floor outside [0, 1] is refused."""
    import nsmo
    from nsmo.detect import calibrate, estimate_log
    from nsmo.detect.calibration import CHANGE_FLOOR
    from nsmo.errors import InputError
    from nsmo.report.experiment import run_log
    from nsmo.sim import Reference, load_scenario, run_scenario

    sc = load_scenario("paper-2dof")
    p0, p1 = np.array([0.0, 0.0]), np.array([0.6, -0.4])
    ref = Reference("waypoints", times=np.array([0.0, 3.0, 5.0, 9.0]), positions=np.array([p0, p0, p1, p1]))
    sc = sc.replace(events=(), duration=9.0, reference=ref, q0=p0)
    est = estimate_log(sc.robot, run_log(run_scenario(sc, protected=False), sc.robot.joint_names), gains=sc.observer)
    alone = calibrate([est], change=True, change_floor=0.0, allow_outliers=True)
    kept = calibrate([est], change=True, allow_outliers=True)
    np.testing.assert_array_equal(kept.tau_s, alone.tau_s)
    assert np.all(alone.tau_c < 0.05 * alone.tau_s)
    np.testing.assert_allclose(kept.tau_c, CHANGE_FLOOR * kept.tau_s)
    assert any("floor" in note and "'joint1'" in note for note in kept.notes)
    with pytest.raises(InputError, match="change_floor"):
        calibrate([est], change=True, change_floor=1.5, allow_outliers=True)
