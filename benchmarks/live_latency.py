"""An arm's command latency from a recording: the periods between a torque write and the torque acting.

    python benchmarks/live_latency.py DRIVE_FOLDER --robot MODEL_URDF [--max 5]

DRIVE_FOLDER is what `nsmo drive` wrote (its log.csv records each write where it was assumed to act). The log is
estimated offline with its torque column delayed by 0, 1, ... periods; the delay whose τ̂_d is quietest where the
torque changes fastest (the first 0.3 s of a trajectory, where it ramps in at its rate limit) is the latency to
give the arm (`franka://HOST?latency=N`). Deterministic on a given recording.
"""

import argparse
import sys
from pathlib import Path

import numpy as np

import nsmo
from nsmo.detect import estimate_log
from nsmo.io import JointLog, read_csv


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("drive", type=Path)
    ap.add_argument("--robot", required=True)
    ap.add_argument("--max", type=int, default=5)
    args = ap.parse_args(argv)
    robot = nsmo.load_robot(args.robot)
    log = read_csv(args.drive / "log.csv").for_robot(robot).resample(stamps="regular", max_gap=50)
    rows = []
    for lag in range(args.max + 1):
        tau = np.vstack([np.repeat(log.tau[:1], lag, axis=0), log.tau[:len(log.tau) - lag]]) if lag else log.tau
        est = estimate_log(robot, JointLog(log.t, log.q, log.joint_names, tau=tau))
        start = est.t - est.t[0] < 0.3
        rows.append((lag, float(np.abs(est.tau_d_hat[start]).max()), np.sqrt((est.tau_d_hat[~start] ** 2).mean())))
    print("delay (periods)   peak |tau_d_hat| in the first 0.3 s   RMS after")
    for lag, peak, rms in rows:
        print(f"{lag:15d}   {peak:34.3f}   {rms:9.4f}")
    best = min(rows, key=lambda r: r[1])[0]
    print(f"latency: {best} (give franka://HOST?latency={best})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
