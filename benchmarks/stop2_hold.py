"""Why stop category 2 misses 50 ms on the UR5 at 0.5 m/s (docs/reactions.md, "Stops on the UR5"; issue 22).

    python benchmarks/stop2_hold.py        # printed, about 10 s

For the UR5's two 0.5 m/s cases of the reaction benchmark (nsmo.sim.reactions), stop2 as the table runs it, and the
same scenario with the plant equal to the model (same thresholds): the time from the flag to rest, when the stop's
reference comes to rest and the fastest joint then, and how long the contact lasts after the flag. For the ball,
over the hold while the ball still presses (from 10 ms after the stop's end): the median rate at which the ball's
torque on the elbow changes, the elbow's position-loop stiffness M_33 k_p at the flag (k_p the controller's position
gain, the product of its poles), their ratio (a held pose gives way at about the load's rate over its stiffness)
and the elbow's median speed.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from nsmo.report.metrics import REST_SPEED
from nsmo.sim import run_scenario
from nsmo.sim.reactions import reaction_case

ELBOW = 2


def case(event: str, same_plant: bool) -> dict:
    sc = reaction_case("ur5", event, 0.5, "stop2")
    if same_plant:
        sc = sc.replace(plant_robot=None, plant=None)
    log = run_scenario(sc, protected=True)
    S, dt = log.signals, sc.dt
    flag = int(np.argmax(S["flags"].any(axis=1)))
    slow = np.abs(S["v"][flag:]).max(axis=1) < REST_SPEED
    hold = int(round(0.02 / dt))
    run = np.convolve(slow, np.ones(hold, dtype=int), "valid") == hold
    rest = flag + int(np.argmax(run))
    held = flag + int(np.argmax(np.abs(S["v_cmd"][flag:]).max(axis=1) == 0.0))     # the stop's reference at rest
    touching = np.flatnonzero(S["force"][flag:, 0] > 0)
    end = flag + (touching[-1] + 1 if len(touching) else 0)
    out = {"rest_ms": (rest - flag) * dt * 1e3, "contact_after_flag_ms": (end - flag) * dt * 1e3,
           "held_ms": (held - flag) * dt * 1e3, "speed_at_hold": float(np.abs(S["v"][held]).max()),
           "joint_at_hold": int(np.abs(S["v"][held]).argmax())}
    if event == "ball":                  # the hold while the ball still presses, from 10 ms after the stop's end
        M = pin.crba(sc.robot.model, sc.robot.model.createData(), S["q_hat"][flag])
        kp = abs(float(sc.controller.K[sc.robot.n + ELBOW, ELBOW]))
        w = slice(held + int(round(0.01 / dt)), end)
        rate = np.abs(np.diff(S["tau_env"][w, ELBOW])) / dt
        out.update(elbow_stiffness=float(M[ELBOW, ELBOW] * kp), elbow_load_rate=float(np.median(rate)),
                   elbow_speed=float(np.median(np.abs(S["v"][w, ELBOW]))))
    return out


def main() -> None:
    for event in ("ball", "clamp"):
        for same in (False, True):
            r = case(event, same)
            line = (f"{event:5s} plant {'= model' if same else '!= model'}: at rest {r['rest_ms']:.0f} ms after the "
                    f"flag; the stop's reference at rest at {r['held_ms']:.0f} ms, joint {r['joint_at_hold'] + 1} "
                    f"then at {r['speed_at_hold']:.3f} rad/s; contact until {r['contact_after_flag_ms']:.0f} ms")
            if event == "ball":
                line += (f"; while it presses on the hold: the ball's torque on the elbow changes at {r['elbow_load_rate']:.0f}"
                         f" N m/s (median), over M33 kp = {r['elbow_stiffness']:.0f} N m/rad that is "
                         f"{r['elbow_load_rate'] / r['elbow_stiffness']:.3f} rad/s; the elbow moves at "
                         f"{r['elbow_speed']:.3f} rad/s (median)")
            print(line)

if __name__ == "__main__":
    main()
