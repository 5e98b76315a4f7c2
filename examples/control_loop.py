"""The protected 1 kHz loop on your robot: one ControlCycle.step per sample.

    python examples/control_loop.py            # UR5
    python examples/control_loop.py panda      # any catalog name or URDF path

A simulated arm stands in for the real one (replace plant.q by your encoder
reading and plant.step(u) by sending u to the drives). At t = 1 s something
pushes joint 2 for 0.3 s; the cycle flags it, yields, and returns to the path.
"""

import sys
import time

import numpy as np

import nsmo
from nsmo.sim import Plant, quantize
from nsmo.sim.environment import Environment, TorqueEvent

robot = nsmo.load_robot(sys.argv[1] if len(sys.argv) > 1 else "ur5")
n, dt = robot.n, 1e-3
obs_gains = nsmo.design_observer(robot, dt, encoder_resolution=2 * np.pi / 2**16)
ctl_gains = nsmo.design_controller(robot, obs_gains)
protection = nsmo.ProtectionParams(n=n, strategy=2, tau_s=np.full(n, 2.0), delta=np.full(n, 10.0), k=np.full(n, 0.2))
cycle = nsmo.ControlCycle(robot, obs_gains, ctl_gains, protection, dt)

q0 = robot.neutral()
push = np.zeros(n)
push[1] = 8.0                                               # N m on joint 2, half-sine
plant = Plant(robot, dt, substeps=2, q0=q0)                 # stands in for the real arm
env = Environment(robot, [TorqueEvent("push", start=1.0, end=1.3, torque=push, shape="pulse")])

first_flag, cycle_us = None, []
for k in range(int(3.0 / dt)):
    t = k * dt
    q_d = q0 + 0.3 * np.sin(t) * np.ones(n)                 # your trajectory: q_d, q̇_d, q̈_d at t
    v_d, a_d = 0.3 * np.cos(t) * np.ones(n), -0.3 * np.sin(t) * np.ones(n)
    y = quantize(plant.q, 2**16)                            # the encoder reading
    t0 = time.perf_counter()
    u = cycle.step(y, q_d, v_d, a_d)                        # observer -> protection -> controller -> bounds
    cycle_us.append((time.perf_counter() - t0) * 1e6)
    if first_flag is None and cycle.protection.flagger.any:
        first_flag = t
        print(f"t = {t:.3f} s: flagged joints {np.nonzero(cycle.reference.flags)[0].tolist()}, "
              f"tau_d_hat = {np.round(cycle.estimate.tau_d, 2).tolist()} N m")
    env.discrete_update(t, dt, plant.q, plant.v)
    plant.step(u, env)                                      # send u to the drives

print(f"detected {1e3 * (first_flag - 1.0):.0f} ms after the push began" if first_flag else "not detected")
print(f"final tracking error {np.abs(plant.q - q_d).max():.4f} rad")
print(f"cycle time: median {np.median(cycle_us):.1f} us, 99th percentile {np.percentile(cycle_us, 99):.1f} us, "
      f"slowest {max(cycle_us[10:]):.0f} us (of a 1000 us period)")
