"""Where the time of `nsmo run paper-2dof` goes: one protected run under cProfile, grouped by part.

    python benchmarks/profile_run.py [SCENARIO]

Prints each part's share of the run's time (cProfile's overhead inflates small
calls, so the shares are indicative), the real-time factor of an unprofiled run, and the share of periods that
leave the control cycle's fused path (a flag up, or a reaction under way).
"""

import cProfile
import pstats
import sys

from nsmo.sim import load_scenario, run_scenario

# Parts, by the functions whose cumulative time they are (each excludes the parts nested in it).
PARTS = {
    "plant: RK4 stages (ABA + compiled stage)": [("plant.py", "step")],
    "environment: events' forces at the stages": [("environment.py", "event_torque"), ("environment.py", "stage_torque")],
    "environment: once per period (friction state, launches)": [("environment.py", "discrete_update")],
    "control cycle (observer, protection, controller, bounds)": [("cycle.py", "step")],
    "obstacle side for Strategy 2 (while flagged)": [("environment.py", "obstacle_side")],
}

sc = load_scenario(sys.argv[1] if len(sys.argv) > 1 else "paper-2dof")
run_scenario(sc)                                   # compile / load the kernels first
log = run_scenario(sc)
wall = log.wall_time_s
prof = cProfile.Profile()
prof.runcall(run_scenario, sc)
st = pstats.Stats(prof)
cum = {}
for (file, _, func), (_, _, _, ct, _) in st.stats.items():
    for part, places in PARTS.items():
        if any(file.endswith(f) and func == fn for f, fn in places):
            cum[part] = cum.get(part, 0.0) + ct
total = next(ct for (file, _, func), (_, _, _, ct, _) in st.stats.items()
             if file.endswith("run.py") and func == "run_scenario")
nested = {"plant: RK4 stages (ABA + compiled stage)": "environment: events' forces at the stages",
          "control cycle (observer, protection, controller, bounds)": "obstacle side for Strategy 2 (while flagged)"}
own = dict(cum)
for outer, inner in nested.items():
    own[outer] = cum.get(outer, 0.0) - cum.get(inner, 0.0)
own["the run loop itself (encoder, logging, checks)"] = total - sum(cum.get(p, 0.0) for p in
                                                                  (set(PARTS) - set(nested.values())))
print(f"{sc.name}: {sc.duration:g} s simulated, {sc.duration / sc.dt:.0f} control periods")
for part, t in sorted(own.items(), key=lambda kv: -kv[1]):
    print(f"  {100 * t / total:5.1f} %  {part}")
print(f"real-time factor without the profiler: {sc.duration / wall:.1f} "
      f"({1e6 * wall * sc.dt / sc.duration:.1f} us per control period)")
# The periods that leave the cycle's fused path (docs/benchmarks.md): a flag up, or a reaction under way or holding
# (mode 1 or 3; a return, mode 2, is fused).
mode = log.signals["mode"]
flagged, reacting = log.signals["flags"].any(axis=1), (mode == 1) | (mode == 3)
print(f"periods off the cycle's fused path: {100 * (flagged | reacting).mean():.1f} % "
      f"(a flag up in {100 * flagged.mean():.1f} %; a return, fused, in {100 * (mode == 2).mean():.0f} %)")
