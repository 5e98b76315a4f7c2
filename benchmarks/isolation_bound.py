"""What any choice of link made from τ̂_d alone could achieve on the isolation sweeps (issue 25's ≥ 95 % target).

    python benchmarks/isolation_bound.py                # both sweeps, benchmarks/results/isolation_bound.json (4 min)
    python benchmarks/isolation_bound.py --write-docs   # docs/isolation.md's table from the JSON

Each contact is run again as the committed sweep ran it (`ur5-isolation`, `panda-isolation`: the same scenario,
identified model, thresholds, flagged interval and surface). It counts when the SMO detected it at 3 times its
thresholds or more and it lies on link 3 or beyond. For each, the fit of eq. (I2) searches every link
(`ContactIsolator(search="all")`). `ContactEstimate.link_costs` then gives each link's best cost c_L over the T
samples fitted. The links within T ε² of the smallest fit τ̂_d as well, to within ε σ per sample: call them the
contact's tie set. No rule that picks a link from τ̂_d can, for any tie set, do better than the true link most
frequent among the contacts with that set. That rule is an oracle, fitted to the answers. Summed over the tie
sets, its score is the bound. It is given for ε = 0.25, 0.5 and 1 σ per sample; 1 σ is the isolator's own point
check. The same is computed on the simulator's noise-free truth, τ_env = J_pᵀF over the same samples. That says
how much of the ambiguity is the arm's geometry: even the true torque is then explained about as well by a point
on another link.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import write_json, write_sections  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
JSON = RESULTS / "isolation_bound.json"
DOC = ROOT / "docs" / "isolation.md"
SWEEPS = ("ur5-isolation", "panda-isolation")
FIRST_LINK, AT_LEAST = 2, 3.0         # links 3 and beyond (joint index 2 on), detected at >= 3 x the thresholds
EPSILONS = (0.25, 0.5, 1.0)


def committed_sweep(name: str):
    """The bundled sweep ``name`` with the identified model its committed folder holds, and that folder's record."""
    from nsmo.sweep import load_sweep

    folder = RESULTS / name
    meta = json.loads((folder / "sweep.json").read_text())
    sweep = load_sweep(name)
    if meta["model"] is not None:
        sweep = dataclasses.replace(sweep, model=str(folder / meta["model"]))
    return sweep, meta


def contact(sweep, meta, index: int) -> dict | None:
    """One run of the sweep: its contact's true link, the SMO's peak |τ̂_d|/τ_s, the samples fitted and each link's
    best cost on τ̂_d and on the true τ_env; ``None`` when it has no contact or no flag rises in its window."""
    from nsmo.detect.isolation import ContactIsolator
    from nsmo.model.surface import ContactSurface
    from nsmo.report.metrics import EVENT_MARGIN_S, event_windows
    from nsmo.sim import run_scenario
    from nsmo.sim.environment import contact_link
    from nsmo.sweep import build_scenario, contact_interval, observer_flags

    sc, factor = build_scenario(sweep, sweep.parameters(index))
    log = run_scenario(sc, protected=sweep.protected)
    S = log.signals
    window = event_windows(log)[0]
    if window is None:
        return None
    a, b = window
    stop = min(b + int(round(EVENT_MARGIN_S / sc.dt)), len(S["t"]) - 1)
    est, tau_s = S["tau_d_hat"], np.asarray(meta["thresholds"]["smo"]) * factor
    span = contact_interval(observer_flags(sc, est, tau_s), (a, stop))
    if span is None:
        return None
    h, end = span
    iso = sweep.isolation
    isolator = ContactIsolator(sc.robot, tau_s, ContactSurface.capsules(sc.robot, iso["radius"], iso["spacing"]),
                               contact=iso["contact"], resolution=iso["resolution"], search="all")
    e = isolator.fit(S["y"][h:end], est[h:end])
    truth = isolator.fit(S["q"][h:end], S["tau_env"][h:end])
    return {"index": index, "link": int(contact_link(sc.robot, sc.events[0])),
            "peak_ratio": round(float((np.abs(est[a:stop + 1]) / tau_s).max()), 4), "chosen": e.joint,
            "samples": e.samples, "costs": np.round(e.link_costs, 6).tolist(),
            "truth_samples": truth.samples, "truth_costs": np.round(truth.link_costs, 6).tolist()}


def bound(contacts: list, key: str, eps: float) -> tuple[int, dict]:
    """The oracle's score (module docstring) and the true links counted per tie set, on ``key`` ("costs" for τ̂_d,
    "truth_costs" for τ_env)."""
    groups = collections.defaultdict(collections.Counter)
    for c in contacts:
        costs = np.array([np.inf if x is None or not np.isfinite(x) else x for x in c[key]])
        T = c["samples" if key == "costs" else "truth_samples"]
        ties = tuple(int(j) for j in np.flatnonzero(costs <= costs.min() + T * eps ** 2))
        groups[ties][c["link"]] += 1
    return sum(max(n.values()) for n in groups.values()), groups


def measure() -> dict:
    out = {"command": "python benchmarks/isolation_bound.py", "sweeps": {}}
    for name in SWEEPS:
        sweep, meta = committed_sweep(name)
        rows = []
        for i in range(sweep.runs):
            c = contact(sweep, meta, i)
            if (i + 1) % 60 == 0 or i + 1 == sweep.runs:
                print(f"{name}: {i + 1}/{sweep.runs} runs", file=sys.stderr, flush=True)
            if c is not None and c["link"] >= FIRST_LINK and c["peak_ratio"] >= AT_LEAST:
                rows.append(c)
        out["sweeps"][name] = rows
    from nsmo.report.folder import versions

    out["versions"] = versions()
    return out


def table(doc: dict) -> str:
    lines = ["| sweep | contacts | link right (the isolator) | best possible from τ̂_d: ε = "
             + " / ".join(f"{e:g}" for e in EPSILONS) + " σ | the same from the true τ_env |", "|---|---|---|---|---|"]
    for name, rows in doc["sweeps"].items():
        n = len(rows)
        right = sum(r["chosen"] == r["link"] for r in rows)
        est = " / ".join(f"{100 * bound(rows, 'costs', e)[0] / n:.1f} %" for e in EPSILONS)
        tru = " / ".join(f"{100 * bound(rows, 'truth_costs', e)[0] / n:.1f} %" for e in EPSILONS)
        lines.append(f"| `{name}` | {n} | {100 * right / n:.1f} % | {est} | {tru} |")
    return "\n".join(lines)


def ties_text(doc: dict) -> str:
    """The largest tie sets at ε = 1 σ on τ̂_d, per sweep, links numbered from 1: what is confused with what."""
    parts = []
    for name, rows in doc["sweeps"].items():
        _, groups = bound(rows, "costs", 1.0)
        big = sorted(((s, n) for s, n in groups.items() if len(s) > 1), key=lambda x: -sum(x[1].values()))[:3]
        cells = ["links " + ", ".join(str(j + 1) for j in s) + " (true: " + ", ".join(
            f"{n[j]} on {j + 1}" for j in sorted(n)) + ")" for s, n in big]
        parts.append(f"`{name}`: " + "; ".join(cells))
    return "\n".join(f"* {p}" for p in parts)


def sections(doc: dict | None = None) -> dict:
    doc = json.loads(JSON.read_text()) if doc is None else doc
    return {"isolation:bound": table(doc) + "\n\nThe largest tie sets (ε = 1 σ, on τ̂_d):\n\n" + ties_text(doc)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--write-docs", action="store_true", help="only write docs/isolation.md's table from the JSON")
    args = p.parse_args()
    if not args.write_docs:
        write_json(JSON, measure())
    for body in sections().values():
        print(body)
    if args.write_docs:
        write_sections(DOC, sections())


if __name__ == "__main__":
    main()
