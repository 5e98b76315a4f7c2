"""Thresholds sized to your arm: calibrate on contact-free logs, check on a held-out one, then find a push.

    python examples/calibrate_thresholds.py                   # makes demo logs first (simulated UR5, 500 Hz)
    python examples/calibrate_thresholds.py free.csv held_out.csv touches.csv ur5   # your logs and robot

The demo's "real" UR5 has Coulomb friction (1-4 N m) and rotor inertia its URDF lacks, so the observer
reads the friction as a disturbance that flips sign with the direction of motion. Static thresholds must
cover it both ways; a dynamic band centred on it (``centre=True``: b_c tanh(q_dot / v_b), the friction it
found) is narrow enough to find a 0.8 N m push on the elbow that they miss. A centred band holds for motions
no faster than the calibration's: validate on a held-out log. The same in one command:
``nsmo calibrate free.csv --robot ur5 --centre --validate held_out.csv --out thresholds.toml``.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import nsmo
from nsmo.detect import estimate_log
from nsmo.detect import calibrate, false_alarm_seconds
from nsmo.io import JointLog, prepare_log, write_csv


def demo_log(robot, path: Path, seconds: float, amplitude: float, push_at: float | None = None) -> Path:
    """500 Hz log of the demo's real UR5 tracking sinusoids with its own controller (a 0.8 N m push on the elbow)."""
    from nsmo.sim import Plant, quantize

    real = nsmo.load_robot("ur5", armature=[0.3, 0.3, 0.2, 0.05, 0.05, 0.05], coulomb=[4.0, 4.0, 2.0, 1.0, 1.0, 1.0])
    dt, q0 = 1 / 500, np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    plant = Plant(real, dt, substeps=4, q0=q0)
    t = np.arange(int(seconds / dt)) * dt
    q, tau = np.zeros((len(t), 6)), np.zeros((len(t), 6))
    for k, tk in enumerate(t):
        q[k] = quantize(plant.q, 2**20)
        qd, vd = q0 + amplitude * np.sin(0.8 * tk), 0.8 * amplitude * np.cos(0.8 * tk)
        M, h = real.mass_matrix(plant.q), real.nonlinear_effects(plant.q, plant.v)
        tau[k] = M @ (400 * (qd - plant.q) + 40 * (vd - plant.v)) + h      # the robot's own controller
        push = np.zeros(6)
        push[2] = 0.8 if push_at is not None and push_at <= tk < push_at + 0.2 else 0.0
        plant.step(tau[k] + push)                     # the push is not in the log: only its effect on q
    return write_csv(JointLog(t, q, robot.joint_names, tau=tau), path)


robot = nsmo.load_robot(sys.argv[4] if len(sys.argv) > 4 else "ur5")
if len(sys.argv) > 3:
    free, held_out, touches = (Path(p) for p in sys.argv[1:4])
else:
    d = Path(tempfile.mkdtemp())
    free = demo_log(robot, d / "free.csv", 12.0, 0.3)
    held_out = demo_log(robot, d / "held_out.csv", 8.0, 0.25)
    touches = demo_log(robot, d / "touches.csv", 8.0, 0.3, push_at=5.0)


def estimate(path):
    return estimate_log(robot, prepare_log(path, robot), encoder_resolution=2 * np.pi / 2**20)


cal, centred = calibrate(estimate(free)), calibrate(estimate(free), centre=True)
print("joint               static tau_s   band about zero: tau_0   centred: tau_0    b_c (the friction it found)")
for i, name in enumerate(robot.joint_names):
    print(f"{name:20s} {cal.tau_s[i]:10.3f} {cal.tau_0[i]:20.3f} {centred.tau_0[i]:16.3f} {centred.b_c[i]:10.3f}")
check = estimate(held_out)
for kind, params in (("static", cal.params(robot.n, dynamic=False, strategy=0)),
                     ("dynamic", cal.params(robot.n, strategy=0)), ("centred", centred.params(robot.n, strategy=0))):
    fa = false_alarm_seconds(robot, check, params)
    hits = estimate_log(robot, prepare_log(touches, robot), protection=params, gains=check.gains).flagged_intervals()
    found = [f"{r['joint']} at {r['start']:.2f} s" for r in hits if r["start"] >= 1.0]   # after the start-up
    print(f"{kind:8s} thresholds: {fa:.3f} s false alarms on {held_out.name}; on {touches.name} flagged: "
          f"{', '.join(found) or 'nothing'}")
