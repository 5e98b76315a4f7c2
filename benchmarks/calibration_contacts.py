"""How far a contact stands above contact-free motion in τ̂_d: the largest |τ̂_d| over the median, per joint, on the
bundled scenarios with their events and without (what sets nsmo.detect.calibration.OUTLIER_RATIO = 20).

    python benchmarks/calibration_contacts.py       # about 15 s; deterministic

Each scenario runs unprotected (flags only), its log is estimated offline with the scenario's observer, and the
first second (the observer's start-up) is left out, as calibration does.
"""

import numpy as np

from nsmo.detect import estimate_log
from nsmo.report.experiment import run_log
from nsmo.sim import load_scenario, run_scenario

CASES = (("paper-2dof", 8.0), ("panda-rope-ball", 4.0), ("ur5-model-error", 16.0))


def ratios(name: str, duration: float, events: bool) -> np.ndarray:
    sc = load_scenario(name)
    sc = sc.replace(duration=duration, **({} if events else {"events": ()}))
    est = estimate_log(sc.robot, run_log(run_scenario(sc, protected=False), sc.robot.joint_names), gains=sc.observer)
    tau = np.abs(est.tau_d_hat[est.t - est.t[0] >= 1.0])
    return tau.max(axis=0) / np.median(tau, axis=0)


if __name__ == "__main__":
    print("| scenario | contact-free: max / median per joint | with its events |")
    print("| --- | --- | --- |")
    for name, duration in CASES:
        clean, hit = ratios(name, duration, False), ratios(name, duration, True)
        print(f"| {name} ({duration:g} s) | {', '.join(f'{r:.1f}' for r in clean)} | "
              f"{', '.join(f'{r:.1f}' for r in hit)} |")
