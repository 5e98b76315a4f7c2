"""Joint logs: CSV/NPZ formats, fitting to a robot (names, currents), uniform time, and every bad input named."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nsmo
from nsmo.io import (
    JointLog,
    prepare_log,
    read_csv,
    read_log,
    read_npz,
    write_csv,
    write_npz,
)
from nsmo.io.csv import parse_columns


def _log(names=("joint1", "joint2"), m=50, dt=0.01, seed=0, **kw):
    rng = np.random.default_rng(seed)
    t = np.arange(m) * dt
    n = len(names)
    return JointLog(t, rng.normal(size=(m, n)), names, tau=kw.pop("tau", rng.normal(size=(m, n))), **kw)


def test_csv_round_trip_keeps_every_digit(tmp_path):
    log = _log(v=np.random.default_rng(1).normal(size=(50, 2)))
    write_csv(log, tmp_path / "a.csv")
    assert (tmp_path / "a.csv").read_text().splitlines()[0] == "t,q.joint1,q.joint2,tau.joint1,tau.joint2,v.joint1,v.joint2"
    back = read_csv(tmp_path / "a.csv")
    for k in ("t", "q", "tau", "v"):
        np.testing.assert_array_equal(getattr(back, k), getattr(log, k))
    write_npz(log, tmp_path / "a.npz")
    np.testing.assert_array_equal(read_npz(tmp_path / "a.npz").tau, log.tau)


def test_header_columns_any_order_and_unknown_ones_ignored(tmp_path):
    p = tmp_path / "b.csv"
    rows = np.arange(12 * 6, dtype=float).reshape(12, 6)
    rows[:, 0] = np.arange(12) * 0.002
    np.savetxt(p, rows, delimiter=",", header="t,tau.b,q.b,note,q.a,tau.a", comments="")
    log = read_csv(p)
    assert log.joint_names == ("b", "a")
    np.testing.assert_array_equal(log.q, rows[:, [2, 4]])
    np.testing.assert_array_equal(log.tau, rows[:, [1, 5]])
    assert any("note" in s for s in log.notes)


def test_column_map_string_and_toml(tmp_path, paper_arm):
    p = tmp_path / "c.csv"
    data = np.random.default_rng(2).normal(size=(20, 9))
    data[:, 0] = np.arange(20) * 1e6          # ns
    np.savetxt(p, data, delimiter=",")
    log = read_csv(p, columns="t,q:3-4,current:7-8", joint_names=paper_arm.joint_names, time_unit="ns")
    np.testing.assert_allclose(log.t, np.arange(20) * 1e-3)
    np.testing.assert_array_equal(log.q, data[:, 3:5])
    np.testing.assert_array_equal(log.current, data[:, 7:9])
    toml = tmp_path / "map.toml"
    toml.write_text('[columns]\nt = 0\nq = [3, 4]\ncurrent = [7, 8]\ntime_unit = "ns"\n')
    log2 = read_csv(p, columns=toml, joint_names=paper_arm.joint_names)
    np.testing.assert_array_equal(log2.current, log.current)
    np.testing.assert_array_equal(log2.t, log.t)
    assert parse_columns("t,q:1-6,current:13-18", 6)[0]["current"] == list(range(13, 19))
    with pytest.raises(nsmo.ConfigError, match="current.*6 column"):
        parse_columns("t,q:1-6,current:13-17", 6)
    with pytest.raises(nsmo.LogError, match="column 11 of the column map is beyond the table's 9 columns"):
        read_csv(p, columns="t,q:3-4,tau:11-12", joint_names=paper_arm.joint_names)


def test_fitting_to_a_robot_by_name_with_currents_and_signs(ur5):
    names = list(ur5.joint_names)
    order = [3, 0, 5, 1, 4, 2]
    cur = np.random.default_rng(3).normal(size=(30, 6))
    raw = JointLog(np.arange(30) * 0.002, np.arange(30 * 7, dtype=float).reshape(30, 7) * 0.01,   # within the limits
                   [names[i] for i in order] + ["gripper_finger"], current=np.column_stack([cur[:, order], np.ones(30)]))
    gain = np.array([12.0, 12.0, 10.0, 4.0, 4.0, 3.0])
    sign = np.array([1, -1, 1, 1, -1, 1])
    fitted = raw.for_robot(ur5, drive_gain=gain.tolist(), torque_sign=sign.tolist())
    assert fitted.joint_names == ur5.joint_names
    np.testing.assert_array_equal(fitted.tau, cur * gain * sign)           # τ = sign · gain · current
    np.testing.assert_array_equal(fitted.q[:, 0], raw.q[:, order.index(0)])
    assert any("gripper_finger" in s for s in fitted.notes)
    with pytest.raises(nsmo.LogError, match=r"no drive gain for joint\(s\) \['shoulder_pan_joint'"):
        raw.for_robot(ur5)
    with pytest.raises(nsmo.LogError, match=r"joint\(s\) \['elbow_joint'\] of robot 'ur5' are not in the log"):
        JointLog(raw.t, raw.q[:, :5], [names[i] for i in order[:5]], tau=cur[:, :5]).for_robot(ur5)


def test_drive_gain_from_the_sidecar(tmp_path):
    import shutil

    from nsmo.model.catalog import bundled_urdf_dir

    shutil.copy(bundled_urdf_dir() / "paper_2dof.urdf", tmp_path / "arm.urdf")
    side = (bundled_urdf_dir() / "paper_2dof.toml").read_text()
    (tmp_path / "arm.toml").write_text(side + "\ndrive_gain = { joint1 = 2.5, joint2 = 0.5 }\ntorque_sign = [1, -1]\n")
    arm = nsmo.Robot.from_urdf(tmp_path / "arm.urdf")
    np.testing.assert_array_equal(arm.drive_gain, [2.5, 0.5])
    log = JointLog(np.arange(12) * 0.01, np.zeros((12, 2)), arm.joint_names, current=np.ones((12, 2)))
    np.testing.assert_array_equal(log.for_robot(arm).tau[0], [2.5, -0.5])
    (tmp_path / "arm.toml").write_text(side + "\ntorque_sign = [1, 0]\n")
    with pytest.raises(nsmo.ConfigError, match=r"torque_sign\[1\]' = 0: expected \+1 or -1"):
        nsmo.Robot.from_urdf(tmp_path / "arm.urdf")


def test_resampling_interpolates_onto_the_median_period():
    rng = np.random.default_rng(4)
    t = np.arange(200) * 0.01 + rng.uniform(-2e-3, 2e-3, 200)
    t[0] = 0.0
    q = np.column_stack([3.0 * t, -t + 1.0])                     # linear: interpolation is exact
    # the stamps as they are (a sampler that truly jitters; the default would put periodic samples on their grid)
    log = JointLog(t, q, ("a", "b"), tau=q.copy()).resample(stamps="measured")
    assert log.uniform
    np.testing.assert_allclose(np.diff(log.t), np.median(np.diff(t)), rtol=1e-12)
    np.testing.assert_allclose(log.q, np.column_stack([3.0 * log.t, -log.t + 1.0]), atol=1e-12)
    up = JointLog(t, q, ("a", "b"), tau=q.copy()).resample(rate=250.0, stamps="measured")
    np.testing.assert_allclose(np.diff(up.t), 0.004, rtol=1e-12)


def test_gaps_refused_or_split():
    t = np.concatenate([np.arange(40) * 0.01, 1.0 + np.arange(40) * 0.01])
    log = _log(m=80)
    log = JointLog(t, log.q, log.joint_names, tau=log.tau)
    with pytest.raises(nsmo.LogError, match=r"1 gap\(s\) .* the first 0.61 s long before row 40 \(t = 1 s\).*--gaps split"):
        log.resample()
    pieces = log.split_gaps()
    assert [len(p) for p in pieces] == [40, 40] and pieces[1].t[0] == 1.0


@pytest.mark.parametrize("mutate, match", [
    (lambda t, q: (t, np.where(np.arange(q.size).reshape(q.shape) == 7, np.nan, q)), r"'q.joint2' is NaN or inf at row 3"),
    (lambda t, q: (np.where(np.arange(t.size) == 5, t[4], t), q), r"duplicate time stamp at row 5"),
    (lambda t, q: (np.where(np.arange(t.size) == 5, t[3] - 0.001, t), q), r"time goes backwards at row 5"),
    (lambda t, q: (t[:4], q[:4]), r"only 4 samples; at least 10"),
])
def test_bad_logs_are_named_errors(mutate, match):
    t, q = mutate(np.arange(20) * 0.01, np.zeros((20, 2)))
    with pytest.raises(nsmo.LogError, match=match):
        JointLog(t, q, ("joint1", "joint2"), tau=np.zeros_like(q))


def test_bad_files(tmp_path, paper_arm):
    (tmp_path / "bin.csv").write_bytes(b"t,q.a\n\xff\xfe\x00\x01\n")
    with pytest.raises(nsmo.LogError, match="bin.csv: not a UTF-8 text file"):
        read_csv(tmp_path / "bin.csv")
    (tmp_path / "words.csv").write_text("t,q.joint1,q.joint2,tau.joint1,tau.joint2\n0,1,2,3,4\n0.1,x,2,3,4\n")
    with pytest.raises(nsmo.LogError, match="words.csv: not a table of numbers"):
        read_csv(tmp_path / "words.csv")
    (tmp_path / "nohdr.csv").write_text("0,1\n1,2\n")
    with pytest.raises(nsmo.LogError, match="no header row: give a column map"):
        read_csv(tmp_path / "nohdr.csv")
    (tmp_path / "notau.csv").write_text("t,q.joint1,q.joint2\n" + "".join(f"{i * 0.01},0,0\n" for i in range(20)))
    with pytest.raises(nsmo.LogError, match="no torque and no current"):
        read_csv(tmp_path / "notau.csv")
    (tmp_path / "x.parquet").write_text("")
    with pytest.raises(nsmo.LogError, match="unknown log format"):
        read_log(tmp_path / "x.parquet")
    with pytest.raises(nsmo.LogError, match="file not found"):
        prepare_log(tmp_path / "missing.csv", paper_arm)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=300) | st.text(alphabet="t,q.ab0123456789.-e\nnan ", max_size=300).map(str.encode))
def test_any_bytes_give_a_log_or_a_log_error(tmp_path, data):
    """A CSV of random bytes (or of characters a CSV log is made of) reads to a log or raises an nsmo error."""
    from nsmo.io import read_log

    p = tmp_path / "r.csv"
    p.write_bytes(data)
    try:
        log = read_log(p)
    except nsmo.NsmoError:
        return
    assert np.isfinite(log.q).all() and np.all(np.diff(log.t) > 0)


def test_semicolon_and_tab_tables_read_as_the_comma_one(tmp_path, paper_arm):
    """Issue 27 item 8: semicolon-delimited CSVs were refused. The separator is the one the first line holds (or
    --delimiter); a semicolon table with decimal commas (a spreadsheet's export in a German locale) reads too."""
    from nsmo.cli import main
    from nsmo.io import read_csv, write_csv
    from nsmo.errors import LogError

    t = np.arange(200) * 1e-3
    q = np.column_stack([np.sin(t), np.cos(t)])
    log = JointLog(t, q, paper_arm.joint_names, tau=0.5 * q)
    comma = write_csv(log, tmp_path / "comma.csv")
    text = comma.read_text()
    variants = {"semi.csv": text.replace(",", ";"), "tab.csv": text.replace(",", "\t"),
                "german.csv": text.replace(",", ";").replace(".", ",").replace("q,joint", "q.joint")
                .replace("tau,joint", "tau.joint")}
    ref = read_csv(comma)
    for name, body in variants.items():
        (tmp_path / name).write_text(body)
        got = read_csv(tmp_path / name)
        assert got.joint_names == ref.joint_names, name
        np.testing.assert_array_equal(got.q, ref.q)
        np.testing.assert_array_equal(got.tau, ref.tau)
    with pytest.raises(LogError, match=r"semi.csv.*give its delimiter, e.g. --delimiter ';'"):
        read_csv(tmp_path / "semi.csv", delimiter=",")
    assert main(["estimate", str(tmp_path / "semi.csv"), "--robot", "paper_2dof", "--delimiter", ";", "--out",
                 str(tmp_path / "e"), "--no-html"]) == 0


def test_periodic_samples_with_jittered_stamps_go_back_on_their_grid():
    """Issue 27 item 7: a driver's stamps jitter around the robot's periodic sampling; `stamps="auto"` puts the
    samples on the grid fitted to the stamps (a missing sample interpolated), so the positions are the samples
    themselves, not interpolated at the wrong times; `"measured"` interpolates at the stamps; stamps further off than
    0.3 periods are not a grid ('regular' refuses them). Epoch stamps (1.7e9 s) count as uniform where float64
    cannot resolve better."""
    from nsmo.errors import LogError

    T, m = 2e-3, 3000
    k = np.delete(np.arange(m), 1234)                          # one sample lost
    rng = np.random.default_rng(3)
    stamps = 5.0 + k * T + rng.uniform(-60e-6, 60e-6, k.size)
    q = np.column_stack([np.sin(3 * k * T), k * T])
    log = JointLog(stamps, q, ("a", "b"), tau=np.zeros_like(q))
    auto = log.resample()
    assert auto.uniform and "stamps jitter by up to" in auto.notes[0] and len(auto) == m
    np.testing.assert_allclose(auto.t[1:] - auto.t[:-1], T, rtol=1e-5)         # the fitted period
    keep = np.ones(m, bool)
    keep[1234] = False
    np.testing.assert_allclose(auto.q[keep], q, atol=1e-12)      # the samples themselves
    measured = log.resample(stamps="measured")
    assert np.abs(measured.q[:, 1] - (measured.t - 5.0)).max() > 1e-5         # interpolated at jittered stamps
    far = JointLog(5.0 + k * T + rng.uniform(-0.8e-3, 0.8e-3, k.size), q, ("a", "b"), tau=np.zeros_like(q))
    assert "stamps jitter" not in far.resample().notes[0]                    # not periodic: stamps as they are
    with pytest.raises(LogError, match=r"ms off the regular grid of [0-9.]+ ms: not periodic samples"):
        far.resample(stamps="regular")
    epoch = JointLog(1.7e9 + np.arange(m) * T, np.zeros((m, 2)), ("a", "b"), tau=np.zeros((m, 2)))
    assert epoch.uniform and epoch.resample(500.0).uniform


def test_overlapping_column_ranges_are_refused():
    """Issue 26 item 8: `--columns t,q:1-6,tau:5-10` gave two signals the same columns."""
    with pytest.raises(nsmo.ConfigError, match=r"key 'columns.tau' = '5-10': expected columns not already given to "
                                               r"'q' \(1-6\)"):
        parse_columns("t,q:1-6,tau:5-10", 6)
    assert parse_columns("t,q:1-6,tau:7-12", 6)[0]["tau"] == list(range(7, 13))
