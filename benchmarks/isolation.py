"""Contact isolation (nsmo.detect.isolation): how well, how fast, and what it cannot resolve; docs/isolation.md's
tables.

    nsmo sweep ur5-isolation --out benchmarks/results/ur5-isolation          # 360 runs, about 1.5 min here
    nsmo sweep panda-isolation --out benchmarks/results/panda-isolation      # 420 runs, about 2 min
    nsmo sweep ur5-isolation-ball --out benchmarks/results/ur5-isolation-ball   # 240 runs, about 1.5 min
    python benchmarks/isolation.py --json benchmarks/results/isolation.json  # speed, two contacts, paper-2dof
    python benchmarks/isolation.py --write-docs

* **speed**: one sample's fit (the candidates of every link, as while a flag is up at the control rate) against the
  Pinocchio calls the control cycle makes each period (ABA + CRBA + RNEA), same process, fastest of 7 blocks; and a
  flagged interval's fit offline (200 ms at 1 kHz) as a multiple of real time;
* **two contacts**: random pairs of normal pushes on two different links from the third on, of random size, the second
  starting while the first is on (half-sines of 25 samples, 15 apart), the arm at 20 random poses: the share the
  isolator reports (not explained, or ambiguous) rather than resolving as one contact;
* **paper-2dof**: Strategy 2 with ``phi_p = "isolated"`` (the rope's side from the fitted contact, ``contact =
  "pull"``) against the simulator's geometry: detections, labels and the rope tension;
* **tolerance**: the point check's ε (0.5, 0.7, 1 σ per sample) on 70 contacts of each committed sweep: how many
  resolve, and how often a resolved one names the right link.

`tests/sweep/test_bundled.py` keeps the docs equal to the results and the committed sweep rows equal to
fresh runs. Speed figures are this machine's (named in the JSON); the ratios are what carry to other machines.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results"
SWEEPS = {"ur5": RESULTS / "ur5-isolation", "panda": RESULTS / "panda-isolation",
          "ur5, balls": RESULTS / "ur5-isolation-ball"}
DOC = ROOT / "docs" / "isolation.md"
sys.path.insert(0, str(ROOT / "benchmarks"))


def _best(fn, blocks: int = 7, reps: int = 50) -> float:
    """The fastest of ``blocks`` blocks of ``reps`` calls, s per call."""
    best = np.inf
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - t0) / reps)
    return best


def speed(name: str) -> dict:
    import nsmo
    from nsmo.control.cycle import ONLINE_SPACING
    from nsmo.detect.isolation import ContactIsolator, default_surface
    from nsmo.model.surface import ContactSurface

    robot = nsmo.load_robot(name)
    rng = np.random.default_rng(0)
    q = pin.neutral(robot.model) + 0.3 * rng.standard_normal(robot.n)
    tau = 5.0 * rng.standard_normal(robot.n)            # every joint out of its band: every link searched
    m, d = robot.model, robot.model.createData()
    v, u = np.zeros(robot.n), np.zeros(robot.n)
    calls = _best(lambda: (pin.aba(m, d, q, v, u), pin.crba(m, d, q), pin.rnea(m, d, q, v, u)), reps=2000)
    out = {"robot": name, "joints": robot.n, "pinocchio_us": calls * 1e6}
    surfaces = (("capsules", ContactSurface.capsules(robot, 0.05)), ("collision", default_surface(robot)),
                ("collision, 2 cm (the cycle's)", default_surface(robot, spacing=ONLINE_SPACING)))
    for label, surface in surfaces:
        iso = ContactIsolator(robot, np.ones(robot.n), surface)
        one = _best(lambda: iso.fit(q, tau))
        qs = np.tile(q, (200, 1)) + 0.001 * np.arange(200)[:, None]
        offline = _best(lambda: iso.fit(qs, np.tile(tau, (200, 1))), blocks=3, reps=3)
        out[label] = {"points": len(surface.joint), "sample_us": one * 1e6, "ratio_to_pinocchio": one / calls,
                      "interval_200ms_s": offline, "realtime_factor": 0.2 / offline}
    return out


def two_contacts(name: str, pairs: int = 200) -> dict:
    import nsmo
    from nsmo.detect.isolation import ContactIsolator
    from nsmo.model.surface import ContactSurface

    robot = nsmo.load_robot(name)
    surface = ContactSurface.capsules(robot, 0.05)
    iso = ContactIsolator(robot, np.full(robot.n, 0.5), surface)
    rng = np.random.default_rng(1)
    m, d = robot.model, robot.model.createData()
    jid = [next(j for j in range(1, m.njoints) if m.joints[j].idx_v == c) for c in range(robot.n)]
    T = 40
    sa = np.sin(np.pi * np.clip(np.arange(T) / 25, 0, 1))[:, None]
    sb = np.sin(np.pi * np.clip((np.arange(T) - 15) / 25, 0, 1))[:, None]
    poses = pin.neutral(m) + 0.5 * rng.standard_normal((20, robot.n))
    counts = {"resolved": 0, "not explained": 0, "ambiguous": 0}
    for k in range(pairs):
        q = poses[k % len(poses)]
        pin.computeJointJacobians(m, d, q)
        links = rng.choice(np.arange(2, robot.n), 2, replace=False)
        tau = np.zeros((T, robot.n))
        for link, shape in zip(links, (sa, sb)):
            i = int(rng.choice(surface.on(int(link))))
            M = d.oMi[jid[link]]
            J = pin.getJointJacobian(m, d, jid[link], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            F = -rng.uniform(20, 60) * (M.rotation @ surface.normals[i])
            rho = M.rotation @ surface.points[i]
            tau += shape * (J[:3].T @ F + J[3:].T @ np.cross(rho, F))
        e = iso.fit(np.tile(q, (T, 1)), tau)
        counts["resolved" if e.resolved else "not explained" if "explain" in e.reason else "ambiguous"] += 1
    return {"robot": name, "pairs": pairs, **{k: v / pairs for k, v in counts.items()}}


def paper_2dof() -> dict:
    from nsmo.report.metrics import scenario_metrics
    from nsmo.sim import load_scenario, run_experiment

    sc = load_scenario("paper-2dof")
    out = {}
    for side in ("geometry", "isolated"):
        run = sc.replace(protection=sc.protection.replace(phi_p=side, contact="pull"))
        ex = run_experiment(run)
        met = scenario_metrics(run, ex.protected, ex.unprotected, run.protection.tau_s)
        out[side] = [{"event": e["name"], "kind": e["kind"], "detected": e["detected"], "latency_s": e["latency_s"],
                      "label": e["label"], "ratio": met["comparison"][e["name"]]["ratio"]}
                     for e in met["runs"]["protected"]["events"]]
    return out


def tolerance(name: str, runs: int = 70, tolerances=(0.5, 0.7, 1.0)) -> dict:
    """The point check's ε against what it buys: ``runs`` contacts of a committed sweep on links 3 and beyond
    (detected by the sliding mode observer, at 3 times its thresholds or more) isolated again with each ε."""
    import dataclasses

    from nsmo.detect import ProtectionParams
    from nsmo.detect.flag import flag_record
    from nsmo.detect.isolation import ContactIsolator
    from nsmo.model.surface import ContactSurface
    from nsmo.report.metrics import contact_errors
    from nsmo.sim import run_scenario
    from nsmo.sim.environment import contact_link
    from nsmo.sweep import load_sweep
    from nsmo.sweep.evaluate import build_scenario

    folder = RESULTS / name
    meta = json.loads((folder / "sweep.json").read_text())
    sw = dataclasses.replace(load_sweep(name), model=str(folder / meta["model"]))
    tau_s = np.array(meta["thresholds"]["smo"])
    found = {t: [] for t in tolerances}
    rng = np.random.default_rng(0)
    pool = [i for i in range(sw.runs) if sw.parameters(i)["event.frame"] not in ("@link:0", "@link:1")]
    for i in rng.choice(pool, runs, replace=False):
        sc, _ = build_scenario(sw, sw.parameters(int(i)))
        S = run_scenario(sc, protected=False).signals
        est, zero = S["tau_d_hat"], np.zeros_like(S["tau_d_hat"])
        flags = flag_record(ProtectionParams(n=sc.robot.n, strategy=0, tau_s=tau_s).flag(sc.dt), est, zero, zero,
                            zero).flags.any(axis=1)
        start = int(round(sc.events[0].start / sc.dt))
        h = start + int(np.argmax(flags[start:]))
        if not flags[h] or (np.abs(S["tau_env"]).max(axis=0) / tau_s).max() < 3:
            continue
        end = h + int(np.argmin(flags[h:]))
        surface = ContactSurface.capsules(sc.robot, sw.isolation["radius"])
        for t in tolerances:
            e = ContactIsolator(sc.robot, tau_s, surface, tolerance=t).fit(S["y"][h:end], est[h:end])
            err = contact_errors(e, S, 0, h, contact_link(sc.robot, sc.events[0]))
            found[t].append((e.resolved, err["link_ok"], err["point_m"]))
    out = {"sweep": name, "contacts": len(found[tolerances[0]]), "tolerance": {}}
    for t, rows in found.items():
        r = np.array(rows, dtype=float)
        ok = r[r[:, 0] > 0.5]
        out["tolerance"][str(t)] = {"resolved": float(r[:, 0].mean()), "resolved_link_ok": float(ok[:, 1].mean()),
                                    "resolved_point_median_m": float(np.median(ok[:, 2])),
                                    "resolved_point_p90_m": float(np.quantile(ok[:, 2], 0.9))}
    return out


def measure() -> dict:
    from nsmo.report.bench import machine

    return {"machine": machine(), "speed": [speed(r) for r in ("ur5", "panda")],
            "two_contacts": [two_contacts(r) for r in ("ur5", "panda")], "paper_2dof": paper_2dof(),
            "tolerance": [tolerance(s) for s in ("ur5-isolation", "panda-isolation")]}


# ---------------------------------------------------------------------------- the docs' tables

def sweep_tables() -> str:
    from nsmo.report.sweep import isolation_text, read_rows, sweep_summary

    parts = []
    for robot, folder in SWEEPS.items():
        meta = json.loads((folder / "sweep.json").read_text())
        s = sweep_summary(read_rows(folder), meta)
        parts += [f"**{robot}** (`nsmo sweep {folder.name}`, {s['done']} runs):", "",
                  isolation_text(s["isolation"]).split("\n", 2)[2]]
        parts.append("")
    return "\n".join(parts).strip()


def results_tables(doc: dict) -> dict:
    m = doc["machine"]
    lines = [f"Measured on {m.get('cpu', '?')} (`python benchmarks/isolation.py`; other machines are 2–3 times "
             "faster or slower, the ratios hold):", "",
             "| robot | surface | candidate points | one sample (µs) | × the cycle's Pinocchio calls | "
             "200 ms interval offline (ms) | × real time |", "|---|---|---|---|---|---|---|"]
    for r in doc["speed"]:
        for label in ("capsules", "collision", "collision, 2 cm (the cycle's)"):
            c = r[label]
            lines.append(f"| {r['robot']} ({r['joints']} joints) | {label} | {c['points']} | {c['sample_us']:.0f} | "
                         f"{c['ratio_to_pinocchio']:.0f} | {c['interval_200ms_s'] * 1e3:.1f} | "
                         f"{c['realtime_factor']:.0f} |")
    two = ["| robot | pairs | reported: one contact does not explain it | reported: ambiguous | resolved as one "
           "contact |", "|---|---|---|---|---|"]
    for r in doc["two_contacts"]:
        two.append(f"| {r['robot']} | {r['pairs']} | {100 * r['not explained']:.0f} % | {100 * r['ambiguous']:.0f} % | "
                   f"{100 * r['resolved']:.0f} % |")
    paper = ["| event | φ_p from the geometry: detected, latency, label, tension ratio | φ_p isolated: detected, "
             "latency, label, tension ratio |", "|---|---|---|"]
    for g, i in zip(doc["paper_2dof"]["geometry"], doc["paper_2dof"]["isolated"]):
        cell = lambda e: (f"{e['detected']}, {e['latency_s'] * 1e3:.0f} ms, {e['label']}, "  # noqa: E731
                          f"{e['ratio']:.3f}")
        paper.append(f"| {g['event']} | {cell(g)} | {cell(i)} |")
    tol = ["| sweep | contacts | ε (σ per sample) | resolved | resolved: link right | point error median / p90 (cm) |",
           "|---|---|---|---|---|---|"]
    for r in doc["tolerance"]:
        for t, f in r["tolerance"].items():
            tol.append(f"| {r['sweep']} | {r['contacts']} | {t} | {100 * f['resolved']:.0f} % | "
                       f"{100 * f['resolved_link_ok']:.0f} % | {100 * f['resolved_point_median_m']:.1f} / "
                       f"{100 * f['resolved_point_p90_m']:.1f} |")
    return {"isolation:speed": "\n".join(lines), "isolation:two": "\n".join(two),
            "isolation:paper": "\n".join(paper), "isolation:sweeps": sweep_tables(),
            "isolation:tolerance": "\n".join(tol)}


def sections() -> dict:
    return results_tables(json.loads((RESULTS / "isolation.json").read_text()))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--json", help="measure and write the results here")
    p.add_argument("--write-docs", action="store_true", help="write docs/isolation.md's tables from the results")
    args = p.parse_args()
    if args.json:
        from _results import write_json

        write_json(Path(args.json), measure())
    if args.write_docs:
        from _results import write_sections

        write_sections(DOC, sections())
    if not (args.json or args.write_docs):
        for key, body in results_tables(measure()).items():
            print(f"## {key}\n{body}\n")


if __name__ == "__main__":
    main()
