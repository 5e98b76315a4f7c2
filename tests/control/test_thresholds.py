"""Dynamic thresholds (Fig. 5 with a moving τ_s) and their calibration from contact-free data."""

import numpy as np
import pytest

import nsmo
from nsmo.control.offline import LogEstimate
from nsmo.control.protection import DisturbanceFlag
from nsmo.control.thresholds import CalibrationError, calibrate


def test_the_threshold_moves_with_speed_acceleration_and_torque():
    """τ_s(t) = τ_0 + c_v|v| + c_a|a| + c_u|u|; hysteresis releases at (1 − h) of this sample's threshold."""
    f = DisturbanceFlag(np.array([1.0]), 1e-3, hysteresis=0.2, hold=0.0, c_v=2.0, c_a=0.5, c_u=0.1)
    one = np.array
    assert not f.update(one([1.5]), one([0.5]), one([0.0]), one([0.0]))[0]     # threshold 2
    np.testing.assert_allclose(f.threshold, [2.0])
    assert f.update(one([1.5]), one([0.0]), one([0.0]), one([0.0]))[0]         # threshold 1: flagged
    f.update(one([0.9]), one([0.0]), one([0.0]), one([0.0]))
    assert f.flags[0]                                                         # 0.9 > release 0.8
    f.update(one([0.9]), one([0.0]), one([0.4]), one([3.0]))                  # threshold 1 + 0.2 + 0.3 = 1.5
    np.testing.assert_allclose(f.threshold, [1.5])
    assert not f.flags[0]                                                     # 0.9 < release 1.2
    static = DisturbanceFlag(np.array([1.0]), 1e-3)
    assert not static.dynamic and static.update(one([1.5]), one([10.0]))[0]    # c = 0: the paper's constant


def test_negative_coefficients_are_refused(tmp_path):
    with pytest.raises(nsmo.ConfigError, match="c_v"):
        nsmo.ProtectionParams(n=2, c_v=[-1.0, 0.0])
    p = tmp_path / "t.toml"
    p.write_text("[protection]\ntau_s = [1.0, 2.0]\nc_a = -0.5\n")
    with pytest.raises(nsmo.ConfigError, match=r"t.toml: key 'protection.c_a' = -0.5"):
        nsmo.ProtectionParams.from_toml(p, n=2)
    p.write_text("[protection]\ntau_s = [1.0, 2.0]\nc_v = [0.1, 0.2]\n")
    pp = nsmo.ProtectionParams.from_toml(p, n=2, strategy=0)
    assert pp.dynamic and pp.strategy == 0 and pp.c_v.tolist() == [0.1, 0.2]


def _estimate(tau, v, dt=1e-3):
    m, n = tau.shape
    t = np.arange(m) * dt
    q = np.cumsum(v, axis=0) * dt
    pp = nsmo.ProtectionParams(n=n, strategy=0)
    return LogEstimate(t, q, None, np.zeros((m, n)), q, v, tau, np.zeros((m, n), bool), np.zeros(m, int),
                       tuple(f"j{i}" for i in range(n)), None, pp, dt)


def test_calibration_covers_every_sample_with_the_margin():
    rng = np.random.default_rng(0)
    m = 12000
    t = np.arange(m) * 1e-3
    v = np.column_stack([np.sin(t), 0.5 * np.cos(2 * t)])
    tau = 0.01 * np.abs(rng.normal(size=(m, 2))) + 0.8 * np.abs(v)          # a residual that grows with speed
    cal = calibrate(_estimate(tau, v), margin=1.5)
    keep = t >= 1.0
    est = _estimate(tau, v)
    from nsmo.control.offline import motion_acceleration

    a = np.abs(motion_acceleration(est.q, est.dt))
    dyn = cal.tau_0 + cal.c_v * np.abs(v) + cal.c_a * a + cal.c_u * 0.0
    assert np.all(dyn[keep] >= 1.5 * tau[keep] - 1e-9)                        # covers every sample
    np.testing.assert_allclose(cal.tau_s, 1.5 * np.quantile(tau[keep], 0.999, axis=0))
    assert np.all(dyn[keep].mean(axis=0) < 0.8 * cal.tau_s)                    # lower on average than the static ones
    assert np.all(cal.c_v + cal.c_a > 0.3)                                     # it uses the motion
    slow = np.abs(v[keep]) <= np.quantile(np.abs(v[keep]), 0.1, axis=0)
    assert np.all(cal.tau_0 >= 1.5 * np.array([np.median(tau[keep][slow[:, i], i]) for i in range(2)]) - 1e-12)


def test_calibration_refuses_a_contact_and_too_little_data():
    rng = np.random.default_rng(1)
    tau = 0.1 * np.abs(rng.normal(size=(8000, 2)))
    v = np.ones((8000, 2)) * 0.1
    tau[5000:5050, 1] = 5.0                                                  # a push in a "contact-free" log
    with pytest.raises(CalibrationError, match=r"joint j1 at t = 5.0\d* s: \|tau_d_hat\| = 5, .* a contact"):
        calibrate(_estimate(tau, v))
    assert calibrate(_estimate(tau, v), allow_outliers=True).notes
    with pytest.raises(CalibrationError, match=r"at least 5 s of contact-free motion .* have 2 s"):
        calibrate(_estimate(tau[:3000], v[:3000]))


def test_calibrated_thresholds_keep_the_paper_runs_detections(tmp_path):
    """paper-2dof: thresholds calibrated on its contact-free motion detect all 5 events with 0 s false alarms."""
    from nsmo.control.offline import estimate_log
    from nsmo.report.experiment import run_log
    from nsmo.report.metrics import run_metrics
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof")
    sc.events = []
    log = run_log(run_scenario(sc, protected=False), sc.robot.joint_names)
    est = estimate_log(sc.robot, log, gains=sc.observer, protection=nsmo.ProtectionParams(n=2, strategy=0))
    cal = calibrate(est)
    for dynamic in (False, True):
        path = tmp_path / f"t{dynamic}.toml"
        table = {"tau_s": cal.tau_0 if dynamic else cal.tau_s}
        if dynamic:
            table.update(c_v=cal.c_v, c_a=cal.c_a, c_u=cal.c_u)
        path.write_text("[protection]\n" + "".join(f"{k} = {np.asarray(v).tolist()}\n" for k, v in table.items()))
        run = load_scenario("paper-2dof", protection=path)
        m = run_metrics(run_scenario(run, protected=False), nsmo.ProtectionParams(n=2, **run.protection).tau_s, run.dt)
        assert [e["detected"] for e in m["events"]] == [True] * 5, dynamic
        assert m["false_alarm_s"] == 0.0, dynamic


def test_ur5_model_error_flags_all_the_time_with_the_urdf():
    """Stage (a) of the bring-up: the URDF as the model and τ_s = 3 N m raise > 1 s of false alarms in the
    contact-free first 10 s (the scenario's plant is heavier, carries a tool, has rotor inertia and friction)."""
    from nsmo.report.metrics import run_metrics
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("ur5-model-error")
    sc.events, sc.duration = [], 10.0
    log = run_scenario(sc, protected=False)
    m = run_metrics(log, nsmo.ProtectionParams(n=6, **sc.protection).tau_s, sc.dt)
    assert m["false_alarm_s"] > 1.0
    assert sc.plant["payload"]["mass"] == 1.0 and sc.plant["mass_scale"] == [1.1] * 6
