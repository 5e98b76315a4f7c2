"""Dynamic thresholds (Fig. 5 with a moving τ_s) and their calibration from contact-free data."""

import numpy as np
import pytest
from scipy.signal import lfilter

import nsmo
from nsmo.detect import LogEstimate
from nsmo.detect import DisturbanceFlag
from nsmo.detect import calibrate
from nsmo.errors import CalibrationError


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


def test_the_ceiling_and_the_centre_of_the_band():
    """τ_s(t) = min(τ_0 + c_v|v|, τ_cap); the flag compares |τ̂ − b| with it, b = b_0 + b_c tanh(v/v_b) + b_v v."""
    one = np.array
    f = DisturbanceFlag(np.array([1.0]), 1e-3, hold=0.0, hysteresis=0.0, c_v=2.0, tau_cap=1.5)
    f.update(one([1.4]), one([1.0]))
    np.testing.assert_allclose(f.threshold, [1.5])                            # min(1 + 2, 1.5)
    assert not f.flags[0] and f.update(one([1.6]), one([1.0]))[0]
    g = DisturbanceFlag(np.array([1.0]), 1e-3, hold=0.0, hysteresis=0.0, b_0=2.0, b_c=1.0, b_v=0.5, b_velocity=0.1,
                        b_vmax=0.5)
    assert g.dynamic
    assert not g.update(one([3.8]), one([0.4]))[0]                            # b = 2 + tanh(4) + 0.5·0.4 ≈ 3.2
    np.testing.assert_allclose(g.centre, [2.0 + np.tanh(4.0) + 0.2])
    g.update(one([3.8]), one([1.0]))                                          # the b_v term stops at v_max = 0.5
    np.testing.assert_allclose(g.centre, [2.0 + np.tanh(10.0) + 0.25])
    assert g.update(one([2.2]), one([1.0]))[0]                                 # |2.2 − 3.25| > 1
    assert not g.update(one([1.5]), one([-1.0]))[0]                           # b = 2 − tanh(10) − 0.25 ≈ 0.75
    assert g.update(one([-0.6]), one([-1.0]))[0]                               # |−0.6 − 0.75| > 1
    with pytest.raises(nsmo.ConfigError, match=r"tau_cap.*at least tau_s"):
        nsmo.ProtectionParams(n=2, tau_s=[1.0, 2.0], tau_cap=[1.5, 1.5])
    with pytest.raises(nsmo.ConfigError, match=r"b_velocity.*positive"):
        nsmo.ProtectionParams(n=2, b_velocity=0.0)
    with pytest.raises(nsmo.ConfigError, match=r"b_vmax.*positive"):
        nsmo.ProtectionParams(n=2, b_vmax=[0.0, 1.0])
    assert nsmo.ProtectionParams(n=2, b_0=[-0.5, 0.5]).dynamic                 # a centre may be negative
    h = DisturbanceFlag(np.array([1.0]), 1e-3, b_c=1.0)                          # v_b = 0.01 rad/s by default
    h.update(one([0.0]), one([0.01]))
    np.testing.assert_allclose(h.centre, [np.tanh(1.0)])
    for key, bad in (("delta_t", -1.0), ("hold", float("nan")), ("return_time", -0.5)):
        with pytest.raises(nsmo.ConfigError, match=key):
            nsmo.ProtectionParams(n=2, **{key: bad})
    # The centre's three first-order lags in a row, from rest, on a step b_0 = 1: α³, then 4α³ − 3α⁴, then → 1.
    alpha = 1.0 - np.exp(-1e-3 / 2e-3)
    lagged = DisturbanceFlag(np.array([1.0]), 1e-3, b_0=1.0, b_lag=2e-3)
    lagged.update(one([0.0]), one([0.0]))
    np.testing.assert_allclose(lagged.centre, [alpha**3], rtol=1e-12)
    lagged.update(one([0.0]), one([0.0]))
    np.testing.assert_allclose(lagged.centre, [4 * alpha**3 - 3 * alpha**4], rtol=1e-12)
    for _ in range(100):
        lagged.update(one([0.0]), one([0.0]))
    np.testing.assert_allclose(lagged.centre, [1.0], rtol=1e-9)
    with pytest.raises(nsmo.InputError, match=r"b_lag: expected a finite non-negative"):
        DisturbanceFlag(np.array([1.0]), 1e-3, b_c=1.0, b_lag=-0.01)
    with pytest.raises(nsmo.ConfigError, match=r"b_lag"):
        nsmo.ProtectionParams(n=2, b_lag=[0.01, -0.01])


def test_negative_coefficients_are_refused(tmp_path):
    with pytest.raises(nsmo.ConfigError, match="c_v"):
        nsmo.ProtectionParams(n=2, c_v=[-1.0, 0.0])
    p = tmp_path / "t.toml"
    p.write_text("[protection]\ntau_s = [1.0, 2.0]\nc_a = -0.5\n")
    with pytest.raises(nsmo.ConfigError, match=r"t.toml: key 'protection.c_a' = -0.5"):
        nsmo.ProtectionParams.from_toml(p, n=2)
    p.write_text("[protection]\ntau_s = [1.0, 2.0]\nc_v = [0.1, 0.2]\nhysteresis = 0.3\n")
    pp = nsmo.ProtectionParams.from_toml(p, n=2, strategy=0)
    assert pp.dynamic and pp.strategy == 0 and pp.c_v.tolist() == [0.1, 0.2] and pp.hysteresis == 0.3


def _estimate(tau, v, dt=1e-3):
    m, n = tau.shape
    t = np.arange(m) * dt
    q = np.cumsum(v, axis=0) * dt
    pp = nsmo.ProtectionParams(n=n, strategy=0)
    return LogEstimate(t, q, None, np.zeros((m, n)), q, v, tau, np.zeros((m, n), bool), np.zeros(m, int),
                       tuple(f"j{i}" for i in range(n)), None, pp, dt)


def _band(cal, tau, v, est):
    from nsmo.detect import motion_acceleration

    a = np.abs(motion_acceleration(est.q, est.dt))
    half = cal.tau_0 + cal.c_v * np.abs(v) + cal.c_a * a                  # u = 0 in these logs; before the ceiling
    centre = cal.b_0 + cal.b_c * np.tanh(v / cal.b_velocity) + cal.b_v * np.clip(v, -cal.b_vmax, cal.b_vmax)
    for i, lag in enumerate(cal.b_lag):                                  # three first-order lags from rest
        if lag > 0:
            alpha = 1.0 - np.exp(-est.dt / lag)
            for _ in range(3):
                centre[:, i] = lfilter([alpha], [1.0, alpha - 1.0], centre[:, i])
    return half, centre


def test_calibration_covers_every_sample_with_the_margin():
    rng = np.random.default_rng(0)
    m = 12000
    t = np.arange(m) * 1e-3
    v = np.column_stack([np.sin(t), 0.5 * np.cos(2 * t)])
    tau = 0.01 * np.abs(rng.normal(size=(m, 2))) + 0.8 * np.abs(v)          # a residual that grows with speed
    keep = t >= 1.0
    est = _estimate(tau, v)
    widths = {}
    for bias in (False, True):
        cal = calibrate(est, margin=1.5, centre=bias)
        half, centre = _band(cal, tau, v, est)
        assert np.all(half[keep] >= 1.5 * np.abs(tau[keep] - centre[keep]) - 1e-9)   # covers every sample
        np.testing.assert_allclose(cal.tau_s, 1.5 * np.quantile(tau[keep], 0.999, axis=0))
        assert np.all(half[keep].mean(axis=0) < 0.8 * cal.tau_s)               # lower on average than the static ones
        widths[bias] = half[keep].mean(axis=0)
        if not bias:
            assert np.all(cal.c_v + cal.c_a > 0.3)                             # it uses the motion
        slow = np.abs(v[keep]) <= np.quantile(np.abs(v[keep]), 0.1, axis=0)
        if not bias:                                                           # the floor: 1.5 × the median at rest
            assert np.all(cal.tau_0 >= 1.5 * np.array([np.median(tau[keep][slow[:, i], i]) for i in range(2)]) - 1e-12)
        np.testing.assert_array_equal(cal.tau_cap, np.maximum(cal.tau_s, cal.tau_0))
        pp = cal.params(2, strategy=0)
        flag = pp.flag(1e-3)
        for k in range(m):                                                     # the flag computes the same band
            flag.update(tau[k], v[k], np.zeros(2), np.zeros(2))
            if k % 500 == 0:
                np.testing.assert_allclose(flag.threshold, np.minimum(half[k], cal.tau_cap), rtol=1e-3, atol=1e-3)
                np.testing.assert_allclose(flag.centre, centre[k], atol=1e-9)
        if not bias:
            assert not (cal.b_0.any() or cal.b_c.any() or cal.b_v.any()) and "b_0" not in cal.table()
    # β = 0 is feasible for the centred LP, so its band is never wider; here a constant band about the residual's
    # middle (0.4 ± 0.6) beats 1.5 × 0.8 |v| on average.
    assert np.all(widths[True] <= widths[False] + 1e-9) and np.all(widths[True] < 0.9 * widths[False])


def test_a_friction_residual_is_the_centre_of_the_band():
    """A residual that is an offset plus Coulomb-like friction the model lacks, 0.3 + 0.6 tanh(v/0.01), and noise
    of ±0.02: the centre recovers it and the band's half-width is 1.5 × the noise, where a band centred on zero
    must span 1.5 × 0.9."""
    rng = np.random.default_rng(3)
    m = 12000
    t = np.arange(m) * 1e-3
    v = np.column_stack([np.sin(1.3 * t), 0.4 * np.cos(t)])
    tau = 0.3 + 0.6 * np.tanh(v / 0.01) + rng.uniform(-0.02, 0.02, size=(m, 2))
    est = _estimate(tau, v)
    cal = calibrate(est, margin=1.5, centre=True)
    np.testing.assert_allclose(cal.b_0, 0.3, atol=0.01)
    np.testing.assert_allclose(cal.b_c, 0.6, atol=0.01)
    np.testing.assert_allclose(cal.b_v, 0.0, atol=0.01)
    half, centre = _band(cal, tau, v, est)
    assert np.all(half[t >= 1.0].mean(axis=0) < 0.04)                           # 1.5 × 0.02 (+ the LP's slack)
    flat = calibrate(est, margin=1.5)
    assert np.all(flat.tau_0 + flat.c_v * 0.05 > 1.2)                         # symmetric: ≥ 1.5 × 0.9 - what |v| buys


def test_calibration_refuses_a_contact_and_too_little_data():
    rng = np.random.default_rng(1)
    tau = 0.1 * np.abs(rng.normal(size=(8000, 2)))
    v = np.ones((8000, 2)) * 0.1
    tau[5000:5050, 1] = 5.0                                                  # a push in a "contact-free" log
    with pytest.raises(CalibrationError, match=r"joint j1 from t = 5.000 to 5.049 s .*: \|tau_d_hat\| up to 5, .* a "
                                               r"contact.*--allow-contacts"):
        calibrate(_estimate(tau, v))
    assert calibrate(_estimate(tau, v), allow_outliers=True).notes
    with pytest.raises(CalibrationError, match=r"at least 5 s of contact-free motion .* have 2 s"):
        calibrate(_estimate(tau[:3000], v[:3000]))


def test_calibrated_thresholds_keep_the_paper_runs_detections(tmp_path):
    """paper-2dof: thresholds calibrated on its contact-free motion detect all 5 events with 0 s false alarms."""
    from nsmo.detect import estimate_log
    from nsmo.report.experiment import run_log
    from nsmo.report.metrics import run_metrics
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof")
    sc = sc.replace(events=())
    log = run_log(run_scenario(sc, protected=False), sc.robot.joint_names)
    est = estimate_log(sc.robot, log, gains=sc.observer, protection=nsmo.ProtectionParams(n=2, strategy=0))
    cal = calibrate(est)
    from nsmo._toml import dumps

    for dynamic in (False, True):
        path = tmp_path / f"t{dynamic}.toml"
        path.write_text(dumps({"protection": cal.table(dynamic)}))
        run = load_scenario("paper-2dof", protection=path)
        m = run_metrics(run_scenario(run, protected=False), run.protection.tau_s, run.dt)
        assert [e["detected"] for e in m["events"]] == [True] * 5, dynamic
        assert m["false_alarm_s"] == 0.0, dynamic


def test_ur5_model_error_flags_all_the_time_with_the_urdf():
    """Stage (a) of the bring-up: the URDF as the model and τ_s = 3 N m raise > 1 s of false alarms in the
    contact-free first 10 s (the scenario's plant is heavier, carries a tool, has rotor inertia and friction)."""
    from nsmo.report.metrics import run_metrics
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("ur5-model-error")
    sc = sc.replace(events=(), duration=10.0)
    log = run_scenario(sc, protected=False)
    m = run_metrics(log, sc.protection.tau_s, sc.dt)
    assert m["false_alarm_s"] > 1.0
    assert sc.plant["payload"]["mass"] == 1.0 and sc.plant["mass_scale"] == [1.1] * 6




def test_thresholds_record_what_they_were_calibrated_for_and_are_checked_on_use(tmp_path, paper_arm, ur5):
    """`nsmo calibrate` writes a [calibrated] table (robot, joints, rate, bandwidth, counts, model hash); the file is
    refused on another robot's joints and warns, naming both values, when used with another encoder resolution."""
    import warnings

    import tomllib

    from nsmo.cli import main
    from nsmo.detect import check_thresholds
    from nsmo.errors import ConfigError
    from nsmo.io import write_csv
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof").replace(events=(), duration=8.0)
    log = tmp_path / "quiet.csv"
    write_csv(run_log(run_scenario(sc, protected=False), paper_arm.joint_names), log)
    thr = tmp_path / "thr.toml"
    assert main(["calibrate", str(log), "--robot", "paper_2dof", "--out", str(thr), "--static"]) == 0
    rec = tomllib.loads(thr.read_text())["calibrated"]
    assert rec["robot"] == "paper_2dof" and rec["joints"] == list(paper_arm.joint_names)
    assert rec["encoder_counts"] == 65536.0 and rec["rate_hz"] == pytest.approx(1000.0) and len(rec["model_sha256"]) == 64
    assert rec["bandwidth_rad_s"] > 0
    with pytest.raises(ConfigError, match=r"thr.toml: key 'calibrated.joints'.*thresholds of another robot"):
        check_thresholds(thr, ur5)
    with pytest.warns(UserWarning, match=r"calibrated at encoder_counts = 65536, used at 1.04858e\+06"):
        check_thresholds(thr, paper_arm, encoder_resolution=2 * np.pi / 2**20)
    with warnings.catch_warnings():
        warnings.simplefilter("error")                          # the same observer: silent
        check_thresholds(thr, paper_arm, dt=1e-3, encoder_resolution=2 * np.pi / 2**16)
    other = tmp_path / "other.toml"                               # as many joints, other names: another robot's
    other.write_text(thr.read_text().replace('"joint1", "joint2"', '"elbow", "wrist"'))
    assert main(["run", "paper-2dof", "--thresholds", str(other), "--out", str(tmp_path / "r"), "--quiet"]) == 2
    assert main(["estimate", str(log), "--robot", "paper_2dof", "--thresholds", str(other), "--out",
                 str(tmp_path / "e")]) == 2
    assert not (tmp_path / "r").exists() and not (tmp_path / "e").exists()
    # ControlCycle checks the record ProtectionParams.from_toml keeps: another rate warns, naming both.
    from nsmo import ControlCycle, ProtectionParams, design_controller, design_observer

    pp = ProtectionParams.from_toml(thr, n=2, strategy=1)
    assert pp.calibrated["rate_hz"] == pytest.approx(1000.0) and pp.replace(strategy=0).calibrated == pp.calibrated
    og = design_observer(paper_arm, 2e-3)
    with pytest.warns(UserWarning, match=r"thr.toml: calibrated at rate_hz = 1000, used at 500"):
        ControlCycle(paper_arm, og, design_controller(paper_arm, og), pp, 2e-3)


def test_encoder_counts_in_the_sidecar_remove_the_silent_default(tmp_path, paper_arm):
    """Issue 27 item 2: with `encoder_counts = 1048576` in the robot's sidecar, design_observer, estimate and
    calibrate design for 2^20 counts (ω = 333 rad/s at 1 kHz, not 2^16's 110) and the thresholds file records it;
    --counts still wins; a count below 4 is refused naming the file."""
    import shutil

    import tomllib

    import nsmo
    from nsmo.cli import main
    from nsmo.io import write_csv
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    urdf = tmp_path / "arm.urdf"
    shutil.copy(paper_arm.source, urdf)
    side = tmp_path / "arm.toml"
    side.write_text(paper_arm.source.with_suffix(".toml").read_text() + "\nencoder_counts = 1048576\n")
    robot = nsmo.load_robot(str(urdf))
    assert robot.encoder_counts == 2**20
    assert nsmo.design_observer(robot, 1e-3).bandwidth == pytest.approx(nsmo.design_observer(
        paper_arm, 1e-3, encoder_resolution=2 * np.pi / 2**20).bandwidth)
    assert nsmo.design_observer(robot, 1e-3).bandwidth > 2.5 * nsmo.design_observer(paper_arm, 1e-3).bandwidth
    sc = load_scenario("paper-2dof").replace(events=(), duration=7.0)
    log = tmp_path / "quiet.csv"
    write_csv(run_log(run_scenario(sc, protected=False), paper_arm.joint_names), log)
    for extra, counts in (([], 2.0**20), (["--counts", "65536"], 2.0**16)):
        thr = tmp_path / f"thr{len(extra)}.toml"
        assert main(["calibrate", str(log), "--robot", str(urdf), "--out", str(thr), "--static", *extra]) == 0
        assert tomllib.loads(thr.read_text())["calibrated"]["encoder_counts"] == counts
    side.write_text("encoder_counts = 2\n")
    with pytest.raises(nsmo.ConfigError, match=r"arm.toml: key 'encoder_counts' = 2: expected at least 4 counts"):
        nsmo.load_robot(str(urdf))


def test_calibration_refuses_the_audits_contact_logs_and_a_still_log(paper_arm):
    """Issue 26 item 1: a paper-2dof log with a rope (1.5–1.8 s) and a ball (5.0–5.1 s) was calibrated (τ_s 3.8 N m,
    then nothing flagged); a 3 N m and (on a closely modelled arm, |τ̂_d| ~ 0.005 N m) a 0.25 N m pulse of 200 ms
    inflated the threshold 600 and 50 times. All are refused now, naming the span; the clean logs are not; a log
    whose τ̂_d is zero throughout is refused too."""
    from nsmo.detect import estimate_log
    from nsmo.io import JointLog
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof").replace(duration=8.0)
    with_events = run_log(run_scenario(sc, protected=False), paper_arm.joint_names)
    with pytest.raises(CalibrationError, match=r"joint joint\d from t = 1\.5\d\d to 1\.\d+ s .*a contact"):
        calibrate(estimate_log(paper_arm, with_events, gains=sc.observer))
    clean = run_log(run_scenario(sc.replace(events=()), protected=False), paper_arm.joint_names)
    est = estimate_log(paper_arm, clean, gains=sc.observer)
    quiet = 0.005 * np.abs(np.random.default_rng(2).normal(size=est.tau_d_hat.shape))   # an arm modelled closely
    for clean_tau, size in ((est.tau_d_hat, 3.0), (quiet, 0.25)):
        base = calibrate(_estimate(clean_tau, est.v_hat, dt=est.dt))
        pulsed = clean_tau.copy()
        on = (est.t >= 4.0) & (est.t < 4.2)
        pulsed[on, 1] += size
        with pytest.raises(CalibrationError, match=r"joint j1 from t = 4\.000 to 4\.199 s"):
            calibrate(_estimate(pulsed, est.v_hat, dt=est.dt))
        kept = calibrate(_estimate(pulsed, est.v_hat, dt=est.dt), allow_outliers=True)
        assert kept.notes and kept.tau_s[1] > 5 * base.tau_s[1]        # what --allow-contacts costs
    still = JointLog(clean.t, np.zeros_like(clean.q), clean.joint_names, tau=np.zeros_like(clean.q))
    with pytest.raises(CalibrationError, match=r"stays below 1e-09 N m throughout"):
        calibrate(estimate_log(paper_arm, still, gains=sc.observer))


def test_logs_that_are_not_alike_get_a_note():
    """Issue 26 item 8: logs of different robots with the same joint names were fitted together without a word."""
    rng = np.random.default_rng(5)
    v = np.ones((8000, 2)) * 0.1
    a = _estimate(rng.uniform(0.04, 0.06, size=(8000, 2)), v)
    b = _estimate(rng.uniform(0.04, 0.06, size=(8000, 2)) * [1.0, 9.0], v)     # joint 2: another arm's error
    notes = calibrate([a, b]).notes
    assert any("not alike on joint j1" in n and "log 2" in n and "log 1" in n for n in notes)
    c = _estimate(np.abs(rng.normal(0.0, 0.05, size=(8000, 2))) * [1.0, 30.0], v)  # so unlike it reads as contacts
    with pytest.raises(CalibrationError, match=r"a contact .* \(and: the logs are not alike on joint j1"):
        calibrate([a, c])
    assert not any("not alike" in n for n in calibrate([a, _estimate(a.tau_d_hat * 1.2, v)]).notes)


def test_estimate_and_drive_design_the_observer_the_thresholds_were_calibrated_with(tmp_path, paper_arm):
    """Found on the FR3: `nsmo drive` designed its observer for the arm's 2^20-count encoders (333 rad/s) while the
    thresholds had been calibrated at 2^16 (110 rad/s), and flagged a contact-free motion dozens of times. With no
    --bandwidth or --counts, the observer of the thresholds' [calibrated] record is the one designed."""
    import json

    from nsmo.cli import main
    from nsmo.io import write_csv
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof").replace(events=(), duration=7.0)
    log = write_csv(run_log(run_scenario(sc, protected=False), paper_arm.joint_names), tmp_path / "quiet.csv")
    thr = tmp_path / "thr.toml"
    assert main(["calibrate", str(log), "--robot", "paper_2dof", "--counts", "1048576", "--out", str(thr),
                 "--static"]) == 0
    for extra, bandwidth in (([], 333.458), (["--bandwidth", "150"], 150.0)):
        out = tmp_path / f"e{len(extra)}"
        assert main(["estimate", str(log), "--robot", "paper_2dof", "--thresholds", str(thr), "--out", str(out),
                     "--no-html", *extra]) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert summary["observer"]["bandwidth_rad_s"] == pytest.approx(bandwidth, rel=1e-3)
    held = tmp_path / "held"
    assert main(["drive", "sim://paper-2dof", "--robot", "paper_2dof", "--hold", "--duration", "0.3", "--thresholds",
                 str(thr), "--strategy", "0", "--out", str(held), "--no-html", "--quiet"]) == 0
    assert json.loads((held / "gains.json").read_text())["observer"]["bandwidth"] == pytest.approx(333.458, rel=1e-3)
