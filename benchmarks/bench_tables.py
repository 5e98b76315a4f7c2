"""Print the Markdown tables of docs/benchmarks.md from the JSON of `nsmo bench --json FILE`.

    python benchmarks/bench_tables.py benchmarks/results/bench.json
"""

import json
import sys

doc = json.load(open(sys.argv[1] if len(sys.argv) > 1 else "benchmarks/results/bench.json"))
print("| robot | n | observer | momentum observer | controller | cycle | cycle, 99th pct | cycle, reacting "
      "| pinocchio | ratio |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for name, r in doc["speed"].items():
    print(f"| {name} | {r['n']} | {r['observer_us']:.1f} | {r['momentum_observer_us']:.1f} | {r['controller_us']:.1f} | "
          f"{r['cycle_us']:.1f} | {r['cycle_p99_us']:.1f} | {r['cycle_reacting_us']:.1f} | {r['pinocchio_us']:.2f} "
          f"| **{r['ratio']:.1f}** |")
print(f"\nreal-time factor: {doc['speed']['paper_2dof']['realtime_factor']:.1f}\n")
rows = doc["quality"]
for counts, noise in sorted({(r["encoder_counts"], r["noise_std_rad"]) for r in rows}):
    sel = [r for r in rows if r["encoder_counts"] == counts and r["noise_std_rad"] == noise]
    obs = list(dict.fromkeys(r["observer"] for r in sel))
    print(f"**{counts} counts/rev, noise {noise:g} rad**\n")
    print("| metric | " + " | ".join(obs) + " |")
    print("| --- |" + " --- |" * len(obs))
    for m in dict.fromkeys(r["metric"] for r in sel):
        vals = [next(r["value"] for r in sel if r["observer"] == o and r["metric"] == m) for o in obs]
        print(f"| {m} | " + " | ".join("-" if v is None else f"{v:.3g}" for v in vals) + " |")
    print()
