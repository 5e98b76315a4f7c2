"""The control cycle and the simulation of this checkout against another commit's, side by side in one run.

    python benchmarks/cycle_ab.py --against COMMIT [--rounds 3]

Checks COMMIT out into a temporary git worktree and times, in alternating child processes (so that a busy
moment of a shared machine hits both), `ControlCycle.step` with no flag up (the fastest of 7 blocks of 20 000
steps) for the paper arm, the UR5 and the Panda, the Pinocchio calls such a cycle cannot avoid (ABA + CRBA +
nonlinear effects, same process), `SlidingModeObserver.update` against its ABA + CRBA calls, and the wall time
of one protected `paper-2dof` run as microseconds per simulated millisecond (also without its events: periods with
no contact, no flag and no reaction). Prints, per tree, the best of the rounds. Wall-clock figures: machine-dependent; the ratios
and the before/after factor are what carry to other machines.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHILD = r"""
import json, time, numpy as np, pinocchio as pin, nsmo
from nsmo import ControlCycle, ProtectionParams, design_controller, design_observer
from nsmo.sim import load_scenario, run_scenario

def best(fn, N=20000, R=7):
    b = 1e9
    for _ in range(R):
        t0 = time.perf_counter()
        for _ in range(N):
            fn()
        b = min(b, (time.perf_counter() - t0) / N)
    return b * 1e6

out = {}
for name in ("paper_2dof", "ur5", "panda"):
    robot = nsmo.load_robot(name); n = robot.n; dt = 1e-3
    og = design_observer(robot, dt); cg = design_controller(robot, og)
    c = ControlCycle(robot, og, cg, ProtectionParams(n=n, tau_s=1e9), dt)
    rng = np.random.default_rng(0)
    q = robot.random_configuration(rng, margin=0.1); z = np.zeros(n); v = rng.normal(size=n); u = rng.normal(size=n)
    for _ in range(1000):
        c.step(q, q, z, z)
    m, d = robot.model, robot.model.createData()
    def unavoidable():
        pin.aba(m, d, q, v, u); pin.crba(m, d, q); pin.nonLinearEffects(m, d, q, v)
    obs = nsmo.SlidingModeObserver(robot, og, dt)
    obs.update(q, u)
    out[name] = {"cycle_us": best(lambda: c.step(q, q, z, z)), "pinocchio_us": best(unavoidable),
                 "observer_us": best(lambda: obs.update(q, u)),
                 "aba_crba_us": best(lambda: (pin.aba(m, d, q, v, u), pin.crba(m, d, q)))}
sc = load_scenario("paper-2dof")
run_scenario(sc.replace(duration=1.0))
wall = min(run_scenario(sc, protected=True).wall_time_s for _ in range(2))
out["sim_us_per_ms"] = wall / (sc.duration / sc.dt) * 1e6
quiet = sc.replace(events=[])                     # the same run without its events: no contact, no flag, no reaction
out["sim_quiet_us_per_ms"] = min(run_scenario(quiet, protected=True).wall_time_s for _ in range(2)) / (sc.duration / sc.dt) * 1e6
print(json.dumps(out))
"""


def measure(tree: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree)}
    with tempfile.TemporaryDirectory() as cwd:          # not the checkout: its nsmo/ would shadow PYTHONPATH
        proc = subprocess.run([sys.executable, "-c", CHILD], env=env, cwd=cwd, capture_output=True, text=True,
                              check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", required=True, help="the commit to compare with (e.g. the last release's)")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(old), args.against], check=True,
                       capture_output=True)
        try:
            runs = {"before": [], "now": []}
            for r in range(args.rounds):
                for key, tree in (("before", old), ("now", ROOT)):
                    runs[key].append(measure(tree))
                    print(f"round {r + 1}, {key}: done", file=sys.stderr, flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old)], check=False,
                           capture_output=True)
    best = {k: {name: min((x[name] for x in v), key=lambda row: row["cycle_us"] if isinstance(row, dict) else row)
                for name in v[0]} for k, v in runs.items()}
    print(f"{'robot':12s} {'before: step us, ratio':>24s} {'now: step us, ratio':>22s}"
          f" {'before: observer us, ratio':>28s} {'now: observer us, ratio':>26s}")
    for name in ("paper_2dof", "ur5", "panda"):
        b, n = best["before"][name], best["now"][name]
        obs = [(r["observer_us"], r["observer_us"] / r["aba_crba_us"]) if "observer_us" in r else (float("nan"),) * 2
               for r in (b, n)]
        print(f"{name:12s} {b['cycle_us']:10.2f} {b['cycle_us'] / b['pinocchio_us']:8.2f}x"
              f" {n['cycle_us']:12.2f} {n['cycle_us'] / n['pinocchio_us']:8.2f}x"
              f" {obs[0][0]:14.2f} {obs[0][1]:8.2f}x {obs[1][0]:14.2f} {obs[1][1]:8.2f}x")
    pin_paper = best["now"]["paper_2dof"]["pinocchio_us"]
    for key in ("before", "now"):
        for what, label in (("sim_us_per_ms", "paper-2dof run"), ("sim_quiet_us_per_ms", "the same, no events")):
            us = best[key].get(what)
            if us is not None:
                print(f"{label}, {key}: {us:.1f} us per simulated ms ({1e3 / us:.1f}x real time, "
                      f"{us / pin_paper:.1f} paper-arm Pinocchio-call sets)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
