"""ROS bags (written here with rosbags' own writers): joints by name, a gripper ignored, jittered stamps;
the estimate from the bag equals the estimate from the same data as CSV."""

import numpy as np
import pytest

import nsmo
from nsmo.detect import estimate_log
from nsmo.io import JointLog, prepare_log, read_bag, write_csv


def _data(robot, m=400, seed=0):
    """Stamps (s, ns) at 500 Hz with ±0.4 ms jitter, and smooth q, tau."""
    rng = np.random.default_rng(seed)
    ns = (np.arange(m) * 2_000_000 + rng.integers(-400_000, 400_000, m) + 5_000_000_000).astype(np.int64)
    sec, nsec = ns // 1_000_000_000, ns % 1_000_000_000
    t = sec + nsec * 1e-9                       # the reader's own conversion of header stamps
    w = np.linspace(1.0, 2.0, robot.n)
    q = 0.3 * np.sin(np.outer(t, w)) + robot.neutral()
    tau = 2.0 * np.cos(np.outer(t, w))
    return sec, nsec, t, q, tau


def _write_bag(path, robot, sec, nsec, q, tau, *, ros1=False, storage="sqlite3"):
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    JS, H = ts.types["sensor_msgs/msg/JointState"], ts.types["std_msgs/msg/Header"]
    T = ts.types["builtin_interfaces/msg/Time"]
    names = list(robot.joint_names)
    order = list(np.random.default_rng(1).permutation(robot.n))
    msg_names = [names[i] for i in order] + ["gripper_finger_joint"]
    if ros1:
        from rosbags.rosbag1 import Writer

        writer = Writer(path)
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3)
    with writer as w:
        c = w.add_connection("/joint_states", JS.__msgtype__, typestore=ts)
        other = w.add_connection("/other", "std_msgs/msg/Header", typestore=ts)
        for k in range(len(sec)):
            hdr = dict(stamp=T(sec=int(sec[k]), nanosec=int(nsec[k])), frame_id="")
            if ros1:
                hdr["seq"] = k
            msg = JS(header=H(**hdr), name=msg_names, position=np.append(q[k, order], 0.04),
                     velocity=np.zeros(robot.n + 1), effort=np.append(tau[k, order], 1.0))
            raw = ts.serialize_ros1(msg, JS.__msgtype__) if ros1 else ts.serialize_cdr(msg, JS.__msgtype__)
            # received slightly after the stamp, out of stamp order now and then
            w.write(c, int(sec[k]) * 1_000_000_000 + int(nsec[k]) + 300_000, raw)
            if k == 0:
                h = H(**hdr)
                w.write(other, 1, ts.serialize_ros1(h, "std_msgs/msg/Header") if ros1 else ts.serialize_cdr(h, "std_msgs/msg/Header"))


@pytest.mark.parametrize("kind", ["ros2-sqlite3", "ros2-mcap", "ros1"])
def test_bag_estimate_equals_the_csv_path(tmp_path, ur5, kind):
    sec, nsec, t, q, tau = _data(ur5)
    bag = tmp_path / ("arm.bag" if kind == "ros1" else "arm")
    _write_bag(bag, ur5, sec, nsec, q, tau, ros1=kind == "ros1", storage=kind.split("-")[-1])
    csv = write_csv(JointLog(t, q, ur5.joint_names, tau=tau), tmp_path / "arm.csv")
    from_bag = prepare_log(bag, ur5)
    from_csv = prepare_log(csv, ur5)
    # The bag's t counts from its first stamp (in integer ns: exact at epoch stamps); the CSV's holds the stamps.
    assert "t from the first stamp, 5.0" in from_bag[0].notes[0]
    np.testing.assert_allclose(from_bag[0].t - from_bag[0].t[0], from_csv[0].t - from_csv[0].t[0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(from_bag[0].q, from_csv[0].q, rtol=0, atol=1e-12)
    a, b = estimate_log(ur5, from_bag), estimate_log(ur5, from_csv)
    np.testing.assert_allclose(a.tau_d_hat, b.tau_d_hat, rtol=0, atol=1e-9)
    assert abs(a.dt - 0.002) < 1e-5 and a.gains.bandwidth == 110.0


def test_bag_errors_name_topic_and_joint(tmp_path, ur5, paper_arm):
    sec, nsec, t, q, tau = _data(ur5, m=20)
    bag = tmp_path / "arm"
    _write_bag(bag, ur5, sec, nsec, q, tau)
    with pytest.raises(nsmo.LogError, match=r"topic /js: not in the bag; topics: \['/joint_states"):
        read_bag(bag, ur5.joint_names, topic="/js")
    with pytest.raises(nsmo.LogError, match="topic /other: has type .*std_msgs/msg/Header.*expected sensor_msgs/msg/JointState"):
        read_bag(bag, ur5.joint_names, topic="/other")
    with pytest.raises(nsmo.LogError, match=r"no message carries the robot's joints \['joint1', 'joint2'\]"):
        read_bag(bag, paper_arm.joint_names)
    with pytest.raises(nsmo.LogError, match=r"lacks joint\(s\) \['extra_joint'\]"):
        read_bag(bag, [*ur5.joint_names, "extra_joint"])
