"""The control cycle and the simulation of this checkout against another commit's, side by side in one run.

    python benchmarks/cycle_ab.py --against COMMIT [--rounds 3]

Checks COMMIT out into a temporary git worktree and times, in alternating child processes (so that a busy
moment of a shared machine hits both), `ControlCycle.step` with no flag up (the fastest of 7 blocks of 20 000
steps) for the paper arm, the UR5 and the Panda, the Pinocchio calls such a cycle cannot avoid (ABA + CRBA +
nonlinear effects, same process), `SlidingModeObserver.update` against its ABA + CRBA calls, and the wall time
of one protected `paper-2dof` run (the fastest of 3) as microseconds per simulated millisecond (also without its events: periods with
no contact, no flag and no reaction). Each ratio is taken within one child (the Pinocchio calls measured in the
same process, just before and after), and the table gives, per tree, the median ratio over the rounds and its range
(a shared machine's busy moment slows one round's calls and not the other's: a ratio across rounds would mix them).
Wall-clock figures: machine-dependent; the ratios and the before/after factor are what carry to other machines.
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
wall = min(run_scenario(sc, protected=True).wall_time_s for _ in range(3))
out["sim_us_per_ms"] = wall / (sc.duration / sc.dt) * 1e6
quiet = sc.replace(events=[])                     # the same run without its events: no contact, no flag, no reaction
out["sim_quiet_us_per_ms"] = min(run_scenario(quiet, protected=True).wall_time_s for _ in range(3)) / (sc.duration / sc.dt) * 1e6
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
    def ratios(rows, num, den):
        r = sorted(num(x) / den(x) for x in rows)
        return r[len(r) // 2] if len(r) % 2 else 0.5 * (r[len(r) // 2 - 1] + r[len(r) // 2]), r[0], r[-1]

    def cell(rows, num, den):
        med, lo, hi = ratios(rows, num, den)
        return f"{med:5.2f}x ({lo:.2f}-{hi:.2f})"

    print(f"median over {args.rounds} rounds (range); us: the fastest round's")
    print(f"{'robot':12s} {'before: cycle':>24s} {'now: cycle':>24s} {'before: observer':>24s} {'now: observer':>24s}")
    for name in ("paper_2dof", "ur5", "panda"):
        cols = []
        for key in ("before", "now"):
            rows = runs[key]
            cols.append(f"{min(x[name]['cycle_us'] for x in rows):6.2f} " +
                        cell(rows, lambda x: x[name]["cycle_us"], lambda x: x[name]["pinocchio_us"]))
        for key in ("before", "now"):
            rows = [x for x in runs[key] if "observer_us" in x[name]]
            cols.append(f"{min(x[name]['observer_us'] for x in rows):6.2f} " +
                        cell(rows, lambda x: x[name]["observer_us"], lambda x: x[name]["aba_crba_us"]) if rows
                        else f"{'-':>24s}")
        print(f"{name:12s} " + " ".join(f"{c:>24s}" for c in cols))
    for key in ("before", "now"):
        for what, label in (("sim_us_per_ms", "paper-2dof run"), ("sim_quiet_us_per_ms", "the same, no events")):
            rows = [x for x in runs[key] if what in x]
            if rows:
                us = min(x[what] for x in rows)
                med, lo, hi = ratios(rows, lambda x: x[what], lambda x: x["paper_2dof"]["pinocchio_us"])
                print(f"{label}, {key}: {med:.1f} paper-arm Pinocchio-call sets per simulated ms ({lo:.1f}-{hi:.1f}); "
                      f"fastest {us:.1f} us ({1e3 / us:.1f}x real time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
