"""Look at any robot in meshcat: a configuration live, and a short run as an HTML replay.

    python examples/visualize_meshcat.py panda              # catalog name (see `nsmo robots`)
    python examples/visualize_meshcat.py my_arm.urdf        # or your URDF (+ sidecar)
    python examples/visualize_meshcat.py ur5 --no-live      # only write ur5-replay.html

The live viewer is meshcat's local server: open the printed URL in a browser.
"""

import sys

import numpy as np

import nsmo
from nsmo.report.viz import live_replay, run_replay, show_configuration, write_replay_html
from nsmo.sim import load_scenario, run_scenario

name = sys.argv[1] if len(sys.argv) > 1 else "panda"
robot = nsmo.load_robot(name)

# A short generic run on this robot: sinusoids, a rope on the end effector, a ball on a middle link.
scenario = load_scenario("generic-rope-ball", robot=name).replace(duration=6.0)
log = run_scenario(scenario, protected=True)
out = f"{robot.name}-replay.html"
write_replay_html(robot, run_replay(log), out)
print(f"wrote {out}: open it in a browser (no server, no network)")

if "--no-live" not in sys.argv:
    vis = show_configuration(robot, np.clip(0.3 * np.ones(robot.n), robot.q_min, robot.q_max))
    print(f"live viewer at {vis.url()} showing q = 0.3 rad; streaming the run next ...")
    live_replay(robot, run_replay(log), speed=1.0, vis=vis)
