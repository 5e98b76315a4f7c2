"""A small closed/open-loop harness for observer and controller tests (uses nsmo.simulation.Plant)."""

import numpy as np

from nsmo.simulation import Plant, quantize


def run_open_loop(robot, observer, disturbance, duration, *, dt=1e-3, counts=2**16, q_ref=None, kp=100.0, kd=20.0):
    """Drive the arm with a computed-torque PD law on the *true* state (the observer is not in the loop).

    Returns arrays t, v_true, tau_d_true, v_hat, tau_d_hat.
    """
    n = robot.n
    q0 = robot.neutral() if q_ref is None else q_ref(0.0)[0]
    plant = Plant(robot, dt, substeps=5, q0=q0)
    u = np.zeros(n)
    log = {k: [] for k in ("t", "v", "d", "vh", "dh")}
    for k in range(int(round(duration / dt))):
        t = k * dt
        est = observer.update(quantize(plant.q, counts), u)
        if q_ref is None:
            qd, vd = q0, np.zeros(n)
        else:
            qd, vd = q_ref(t)
        u = robot.mass_matrix(plant.q) @ (kp * (qd - plant.q) + kd * (vd - plant.v)) + robot.nonlinear_effects(plant.q, plant.v)
        for key, val in (("t", t), ("v", plant.v), ("d", disturbance(t)), ("vh", est.v), ("dh", est.tau_d)):
            log[key].append(val)
        plant.step(u, lambda tt, q, v: disturbance(tt))
    return {k: np.array(v) for k, v in log.items()}
