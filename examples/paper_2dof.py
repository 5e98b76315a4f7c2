"""Run the paper's 2-DoF experiment from Python and show its figures.

    python examples/paper_2dof.py            # writes paper-2dof-run/ and opens the figures
    python examples/paper_2dof.py --no-show  # headless
"""

import sys

import matplotlib.image as mpimg
import matplotlib.pyplot as plt

from nsmo.report.experiment import summary_table, write_experiment
from nsmo.report.plots import FIGURES
from nsmo.sim import load_scenario, run_experiment

scenario = load_scenario("paper-2dof")          # or load_scenario("my_scenario.toml")
runs = run_experiment(scenario)                 # runs.protected, runs.unprotected: every signal against time
metrics = write_experiment(scenario, runs, "paper-2dof-run")   # metrics, logs, figures, replay.html
print(summary_table(metrics))

# Numbers straight from the metrics (schema: docs/scenarios.md).
for event in metrics["runs"]["protected"]["events"]:
    print(f"{event['name']:14s} detected after {event['latency_s'] * 1e3:.0f} ms as '{event['label']}'")

print("replay: paper-2dof-run/replay.html (opens in any browser, no server needed)")

if "--no-show" not in sys.argv:
    for name in FIGURES:
        plt.figure(figsize=(11, 5))
        plt.imshow(mpimg.imread(f"paper-2dof-run/{name}"))
        plt.axis("off")
    plt.show()
