"""Every reaction against a ball impact and a clamping wall, at two speeds, on the paper arm, the UR5 and the Panda.

    python benchmarks/reactions.py                # run the grid, write benchmarks/results/reactions.json
    python benchmarks/reactions.py --write-docs   # and put its table into docs/reactions.md
    python benchmarks/reactions.py --rate 1000    # the same with drives limited to 1000 N m/s (table printed only)

The cases are nsmo.sim.reactions' (the plant differs from the model; thresholds from a contact-free run of the same
motion); each row is nsmo.report.reactions.reaction_row. Deterministic: tests/sim/test_reactions.py re-runs some
rows and compares them with the committed JSON, and checks the docs' table against it.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from _results import write_json, write_sections  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "reactions.json"
DOC = ROOT / "docs" / "reactions.md"
ROBOTS, EVENTS, SPEEDS = ("paper_2dof", "ur5", "panda"), ("clamp", "ball"), (0.25, 0.5)


def write_docs(table: str) -> None:
    write_sections(DOC, {"reactions:table": table})


def main() -> None:
    from nsmo.report.folder import versions
    from nsmo.report.reactions import REACTION_ORDER, reaction_row, reaction_table

    rate = float(sys.argv[sys.argv.index("--rate") + 1]) if "--rate" in sys.argv else None
    rows, t0 = [], time.perf_counter()
    total = len(ROBOTS) * len(EVENTS) * len(SPEEDS) * len(REACTION_ORDER)
    for robot in ROBOTS:
        for event in EVENTS:
            for speed in SPEEDS:
                for s in REACTION_ORDER:
                    rows.append(reaction_row(robot, event, speed, s, torque_rate_limit=rate))
                    done = len(rows)
                    eta = (time.perf_counter() - t0) / done * (total - done)
                    print(f"\r{done}/{total} runs, about {eta:.0f} s left ", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    if rate is not None:                          # a what-if: printed, the committed results left as they are
        print(f"Drives limited to {rate:g} N m/s:\n")
        print(reaction_table(rows))
        return
    write_json(RESULTS, {"rows": rows, "versions": versions(),
                         "command": "python benchmarks/reactions.py --write-docs"})
    table = reaction_table(rows)
    print(table)
    if "--write-docs" in sys.argv:
        write_docs(table)


if __name__ == "__main__":
    main()
