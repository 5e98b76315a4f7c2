"""The results tables of README.md and docs/scenarios.md, from a fresh `nsmo run paper-2dof`.

    python docs/make_tables.py            # print both tables
    python docs/make_tables.py --write    # and put them into README.md and docs/scenarios.md

`tests/test_docs.py` runs the scenario and checks that the committed tables hold its numbers
(within 3 ms and 3 %: floating-point rounding differs a little between CPUs).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README_START, README_END = "It prints a table like\n\n```text\n", "...\n```"
DOCS_HEAD = "| event | onset (s) | peak ratio to τ_s (unprotected) | latency (ms) | Table I label | peak force unprotected → protected |"


def metrics() -> dict:
    from nsmo.report.experiment import experiment_metrics
    from nsmo.sim import load_scenario, run_experiment

    sc = load_scenario("paper-2dof")
    return experiment_metrics(sc, run_experiment(sc))


def readme_table(m: dict) -> str:
    """The first lines of `nsmo run paper-2dof`'s summary (header and the first two events)."""
    from nsmo.report.experiment import summary_table

    lines = summary_table(m).splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("event"))
    return "\n".join([lines[head]] + lines[head + 2:head + 4]) + "\n"


def docs_table(m: dict) -> str:
    P, U = m["runs"]["protected"], m["runs"]["unprotected"]
    rows = [DOCS_HEAD, "| --- | --- | --- | --- | --- | --- |"]
    for p, u in zip(P["events"], U["events"]):
        ratio = p["peak_force_N"] / u["peak_force_N"]
        force = f"{u['peak_force_N']:.2f} N → {p['peak_force_N']:.2f} N" + (f" ({ratio:.2f})" if p["kind"] == "rope" else "")
        rows.append(f"| {p['name']} | {p['start']:.3f} | {u['peak_ratio_to_tau_s']:.2f} | {p['latency_s'] * 1e3:.0f} | "
                    f"{p['label']} | {force} |")
    return "\n".join(rows) + "\n"


def write(m: dict) -> None:
    readme = (ROOT / "README.md").read_text()
    a = readme.index(README_START) + len(README_START)
    b = readme.index(README_END, a)
    (ROOT / "README.md").write_text(readme[:a] + readme_table(m) + readme[b:])
    doc = (ROOT / "docs" / "scenarios.md").read_text()
    a = doc.index(DOCS_HEAD)
    b = doc.index("\n\n", a) + 1
    (ROOT / "docs" / "scenarios.md").write_text(doc[:a] + docs_table(m) + doc[b:])


def numbers(text: str) -> list:
    """The numbers of a table row: ints where written without a decimal point, floats otherwise."""
    return [float(x) if "." in x else int(x) for x in re.findall(r"-?\d+\.\d+|-?\d+", text)]


if __name__ == "__main__":
    m = metrics()
    print(readme_table(m))
    print(docs_table(m))
    if "--write" in sys.argv:
        write(m)
        print("wrote README.md and docs/scenarios.md")
