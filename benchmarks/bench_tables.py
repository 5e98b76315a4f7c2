"""The Markdown tables of docs/benchmarks.md from the JSON of `nsmo bench --json FILE`.

    python benchmarks/bench_tables.py [benchmarks/results/bench.json]   # print them
    python benchmarks/bench_tables.py --write-docs [FILE]               # put them into docs/benchmarks.md

The speed table and the machine line come from the JSON (wall-clock figures: machine-dependent); the detection
quality tables are deterministic, and tests/test_docs.py checks them against a fresh `nsmo.report.bench.quality()`.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "benchmarks.md"
RESULTS = ROOT / "benchmarks" / "results" / "bench.json"


def machine_line(doc: dict) -> str:
    m = doc["machine"]
    versions = ", ".join(f"{k} {v}" for k, v in m.get("versions", {}).items())
    return (f"Machine of the speed figures: {m.get('cpu', m['processor'])}, {m.get('cores', '?')} cores "
            f"({m['system']}), Python {m['python']}" + (f", {versions}" if versions else "") + ".")


def speed_markdown(doc: dict) -> str:
    lines = [machine_line(doc), "",
             "| robot | n | observer | momentum observer | controller | cycle | cycle, 99th pct | cycle, reacting "
             "| pinocchio | ratio | public path |", "|" + " --- |" * 11]
    for name, r in doc["speed"].items():
        if not isinstance(r, dict):
            continue
        lines.append(f"| {name} | {r['n']} | {r['observer_us']:.1f} | {r['momentum_observer_us']:.1f} | "
                     f"{r['controller_us']:.1f} | {r['cycle_us']:.1f} | {r['cycle_p99_us']:.1f} | "
                     f"{r['cycle_reacting_us']:.1f} | {r['pinocchio_us']:.2f} | **{r['ratio']:.1f}** | "
                     f"{r['public_path_us']:.1f} |")
    rtf = doc["speed"]["paper_2dof"].get("realtime_factor")
    if rtf is not None:
        lines += ["", f"Real-time factor of `nsmo run paper-2dof` in this run: **{rtf:.1f}**."]
    return "\n".join(lines)


def quality_markdown(rows: list) -> str:
    from nsmo.report.bench import quality_grid

    out = []
    for counts, noise, obs, table in quality_grid(rows):
        power = {65536: "2¹⁶", 1048576: "2²⁰"}.get(counts, str(counts))
        out += [f"**{power} counts/rev, noise {noise:g} rad**", "", "| metric | " + " | ".join(obs) + " |",
                "| --- |" + " --- |" * len(obs)]
        out += [f"| {m} | " + " | ".join("-" if v is None else f"{v:.3g}" for v in vals) + " |" for m, vals in table]
        out.append("")
    return "\n".join(out).rstrip("\n")


def doc_tables(doc: dict) -> dict:
    return {"speed": speed_markdown(doc), "quality": quality_markdown(doc["quality"])}


def write_docs(doc: dict) -> None:
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from _results import write_sections

    write_sections(DOC, {f"bench:{name}": tab for name, tab in doc_tables(doc).items()})


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--write-docs"]
    doc = json.loads(Path(args[0] if args else RESULTS).read_text())
    if "--write-docs" in sys.argv:
        write_docs(doc)
    for tab in doc_tables(doc).values():
        print(tab, end="\n\n")
