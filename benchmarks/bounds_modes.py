"""The three `bounds` modes of the protection on the bundled scenarios: which stay safe.

    python benchmarks/bounds_modes.py

For paper-2dof, panda-rope-ball and generic-rope-ball on UR5, one protected run per
mode (`any`, the default; `flagged`; `always`): per event the detection latency, then
the largest commanded torque as a multiple of the joint's effort limit, the largest
tracking error, or the time the simulated arm diverged.
"""

import numpy as np

from nsmo.errors import NsmoError
from nsmo.report.metrics import run_metrics
from nsmo.sim import load_scenario, run_scenario

for name, robot in (("paper-2dof", None), ("panda-rope-ball", None), ("generic-rope-ball", "ur5")):
    for bounds in ("any", "flagged", "always"):
        sc = load_scenario(name, robot=robot)
        sc = sc.replace(protection=sc.protection.replace(bounds=bounds))
        tag = f"{name}{'' if robot is None else ' --robot ' + robot}, bounds = {bounds!r}:"
        try:
            log = run_scenario(sc, protected=True)
        except NsmoError as exc:
            print(f"{tag:48s} {exc}")
            continue
        S = log.signals
        m = run_metrics(log, sc.protection.tau_s, sc.dt)
        latencies = " ".join(f"{e['latency_s'] * 1e3:.0f}" if e["detected"] else "-" for e in m["events"])
        over = (np.abs(S["u"]) / sc.robot.tau_max).max()
        err = np.abs(S["q"] - S["q_ref"]).max()
        print(f"{tag:48s} latencies {latencies} ms; max |u| / effort limit {over:.2f}; max tracking error {err:.2f} rad")
