"""Time to read and estimate a 60 s, 6-joint, 500 Hz log (CSV and ROS 2 bag), as `nsmo estimate` does.

    python benchmarks/estimate_speed.py

Wall-clock, so machine-dependent: besides the seconds, it prints the estimation's cost per
sample as a ratio to the Pinocchio calls the observer cannot avoid (ABA + CRBA), measured in
the same run. Target (issue 11): reading and estimating take ≤ 5 s.
"""

from __future__ import annotations

import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import nsmo
from nsmo.detect import estimate_log
from nsmo.io import JointLog, prepare_log, write_csv

RATE, DURATION = 500, 60.0


def _bag(path, robot, t, q, tau):
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    JS, H, T = (ts.types[k] for k in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header", "builtin_interfaces/msg/Time"))
    with Writer(path, version=9) as w:
        c = w.add_connection("/joint_states", JS.__msgtype__, typestore=ts)
        for k in range(len(t)):
            ns = int(round(t[k] * 1e9))
            msg = JS(header=H(stamp=T(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=""), name=list(robot.joint_names),
                     position=q[k], velocity=np.zeros(robot.n), effort=tau[k])
            w.write(c, ns, ts.serialize_cdr(msg, JS.__msgtype__))


def main() -> int:
    robot = nsmo.load_robot("ur5")
    rng = np.random.default_rng(0)
    m = int(RATE * DURATION)
    t = np.arange(m) / RATE + rng.uniform(-2e-4, 2e-4, m)
    t[0] = 0.0
    w = np.linspace(0.5, 1.5, robot.n)
    q = 0.5 * np.sin(np.outer(t, w)) + np.array([0.0, -1.0, 1.0, -1.5, -1.5, 0.0])
    tau = 10 * np.cos(np.outer(t, w))
    with tempfile.TemporaryDirectory() as d:
        csv = write_csv(JointLog(t, q, robot.joint_names, tau=tau), Path(d) / "log.csv")
        bag = Path(d) / "bag"
        _bag(bag, robot, t, q, tau)
        est_log = prepare_log(csv, robot)           # warm-up: kernels loaded, caches filled
        estimate_log(robot, est_log)
        rows = []
        for name, path in (("CSV", csv), ("ROS 2 bag (sqlite3)", bag)):
            t0 = time.perf_counter()
            pieces = prepare_log(path, robot)
            t1 = time.perf_counter()
            est = estimate_log(robot, pieces)
            t2 = time.perf_counter()
            rows.append((name, t1 - t0, t2 - t1, est.t.shape[0]))
    model, data = robot.model, robot.model.createData()
    qq, vv, uu = q[0], np.zeros(robot.n), tau[0]
    reps = 20000
    t0 = time.perf_counter()
    for _ in range(reps):
        pin.aba(model, data, qq, vv, uu)
        pin.crba(model, data, qq)
    pin_us = (time.perf_counter() - t0) / reps * 1e6
    print(f"machine: {platform.processor() or platform.machine()}, Python {platform.python_version()}, "
          f"Pinocchio {pin.__version__}")
    print(f"{'format':22s} {'read + resample s':>17s} {'estimate s':>10s} {'total s':>8s} {'us/sample':>9s} "
          f"{'/ (ABA+CRBA)':>12s}")
    for name, read_s, est_s, samples in rows:
        per = est_s / samples * 1e6
        print(f"{name:22s} {read_s:17.2f} {est_s:10.2f} {read_s + est_s:8.2f} {per:9.1f} {per / pin_us:12.1f}")
    print(f"(ABA + CRBA on UR5: {pin_us:.2f} us here; {m} samples)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
