"""Your robot's recorded data through the observer: read a log, estimate, see where it was pushed.

    python examples/estimate_from_log.py                      # makes a demo log first (simulated UR5, 125 Hz)
    python examples/estimate_from_log.py my_log.csv ur5       # your log and robot (catalog name or URDF)

A log is a CSV with a header ``t, q.<joint>..., tau.<joint>...`` (or ``current.<joint>`` with
``drive_gain`` in the robot's sidecar), an NPZ, or a ROS bag with JointState messages; see
README "Your robot's data". The same in one command: ``nsmo estimate LOG --robot ROBOT --out DIR``.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import nsmo
from nsmo.detect import estimate_log
from nsmo.io import JointLog, prepare_log, write_csv


def demo_log(robot, path: Path) -> Path:
    """125 Hz log of a UR5 whose real dynamics have rotor inertia the URDF lacks, pushed on joint 2 at t = 3 s."""
    from nsmo.sim import Plant, quantize

    real = nsmo.load_robot("ur5", armature=[0.3, 0.3, 0.2, 0.05, 0.05, 0.05])
    dt, q0 = 1 / 125, np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    plant = Plant(real, dt, substeps=8, q0=q0)
    t = np.arange(int(6 / dt)) * dt
    q, tau = np.zeros((len(t), 6)), np.zeros((len(t), 6))
    for k, tk in enumerate(t):
        q[k] = quantize(plant.q, 2**16)
        qd = q0 + 0.2 * np.sin(1.5 * tk)
        M, h = real.mass_matrix(plant.q), real.nonlinear_effects(plant.q, plant.v)
        tau[k] = M @ (100 * (qd - plant.q) - 20 * plant.v) + h      # the robot's own controller
        push = np.zeros(6)
        push[1] = 25.0 if 3.0 <= tk < 3.3 else 0.0
        plant.step(tau[k] + push)                    # the push is not in the log: only its effect on q
    return write_csv(JointLog(t, q, robot.joint_names, tau=tau), path)


robot = nsmo.load_robot(sys.argv[2] if len(sys.argv) > 2 else "ur5")
if len(sys.argv) > 1:
    log_path = Path(sys.argv[1])
else:
    log_path = demo_log(robot, Path(tempfile.mkdtemp()) / "ur5_125hz.csv")
pieces = prepare_log(log_path, robot)                             # the robot's joints, torques, a uniform grid
est = estimate_log(robot, pieces, protection=nsmo.ProtectionParams(n=robot.n, tau_s=10.0))
print(f"{log_path.name}: {len(est.t)} samples at {1 / est.dt:.0f} Hz; observer {est.gains.name} ({est.gains.note})")
for r in est.flagged_intervals():
    print(f"flagged {r['joint']} from {r['start']:.3f} s to {r['end']:.3f} s, peak |tau_d_hat| {r['peak_tau_d_hat']:.1f} N m")
