"""What each friction term of identification buys, on the stick–slip UR5 of `ur5-hold-push`.

    python benchmarks/friction_terms.py [--quick] [--json benchmarks/results/friction_terms.json] [--write-docs]

The plant is `ur5-hold-push`'s: 10 % heavier than the URDF, a 1 kg tool, rotor inertia, and friction as real drives
have it (Coulomb, static friction above it with a Stribeck curve, joints that stick at rest, friction that grows
with the carried torque: 5 % of it). Under nsmo's controller (nominal model) it runs a 30 s `nsmo excite`
trajectory, then a different 20 s one for validation; the logs are the encoder reading and the applied torque. The
consistent identification (Wensing et al. 2017) is run with the regressor's friction terms added one at a time:

1. rigid body, rotor inertia, viscous and Coulomb friction (symmetric: `offsets=False`);
2. + torque offsets τ_0 (Coulomb friction that differs with the direction: F_c ± τ_0; nsmo's default);
3. + load-dependent Coulomb friction μ |τ| tanh(q̇/v_c) (`load_friction=True`, `nsmo identify --load-friction`);
4. + static friction above Coulomb's, a Stribeck term ΔF_s exp(−(q̇/v_s)²) tanh(q̇/v_c) at the plant's v_s
   (`stribeck_velocity=0.02`, `nsmo identify --stribeck 0.02`).

Reported per joint: the validation torque RMS of each identified model as a share of the nominal model's, and the
load-dependent terms with their standard errors. Deterministic (no wall clock). `tests/test_docs.py` keeps
docs/bringup.md's table equal to the committed results.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "friction_terms.json"
DOC = ROOT / "docs" / "bringup.md"
sys.path.insert(0, str(ROOT / "benchmarks"))

#: A joint "moves" in a sample when |q̇| is at least this, rad/s (the stick–slip's domain is below it).
MOVING = 0.05
VARIANTS = {"symmetric Coulomb": dict(offsets=False, load_friction=False),
            "+ offsets (direction-dependent)": dict(offsets=True, load_friction=False),
            "+ load-dependent Coulomb": dict(offsets=True, load_friction=True),
            "+ Stribeck (v_s = 0.02 rad/s)": dict(offsets=True, load_friction=True, stribeck_velocity=0.02)}


def simulate(robot, traj, name: str, folder: Path):
    """The trajectory run on ur5-hold-push's arm under nsmo's controller: the log a real arm would record."""
    from nsmo._toml import load_toml
    from nsmo.identify.excite import write_trajectory
    from nsmo.report.experiment import run_log
    from nsmo.sim import bundled_scenarios, run_scenario
    from nsmo.sim.scenario import scenario_from_dict

    path = bundled_scenarios()["ur5-hold-push"]
    doc = load_toml(path)                       # its arm, friction and encoders; the trajectory, no events
    csv = write_trajectory(traj, robot.joint_names, folder / f"{name}.csv")
    doc.update(duration=float(traj.period), events=[], reference={"kind": "trajectory", "file": str(csv)},
               protection={"strategy": 0, "tau_s": 1000.0})
    return run_log(run_scenario(scenario_from_dict(doc, str(path), folder), protected=False), robot.joint_names)


def run(quick: bool = False) -> dict:
    import nsmo
    from nsmo.identify import identify_arm, samples_from_log
    from nsmo.identify.excite import excite
    from nsmo.report.identification import prediction_rms, torque_predictions

    robot = nsmo.load_robot("ur5")
    q0 = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    dur, vdur, it = (12.0, 8.0, 15) if quick else (30.0, 20.0, 40)
    traj, _ = excite(robot, dur, harmonics=5, q0=q0, iterations=it)
    vtraj, _ = excite(robot, vdur, harmonics=4, q0=q0, max_excursion=0.8, iterations=max(10, it // 2), seed=3)
    with tempfile.TemporaryDirectory() as d:
        S = samples_from_log(simulate(robot, traj, "excite", Path(d)))
        V = samples_from_log(simulate(robot, vtraj, "valid", Path(d)))
    out = {"joints": list(robot.joint_names), "excitation_s": dur, "validation_s": vdur, "variants": {}}
    for label, kw in VARIANTS.items():
        r = identify_arm(robot, [S], method="consistent", **kw)
        nom, idn, meas, pred = prediction_rms(robot, r, [V])
        _, nominal, _ = torque_predictions(robot, r, [V])
        moving = np.abs(V.v) >= MOVING
        rms = [np.sqrt(((x - meas)[moving[:, j], j] ** 2).mean()) for x in (nominal, pred) for j in range(robot.n)]
        row = {"validation_rms_nominal": nom.tolist(), "validation_rms_identified": idn.tolist(),
               "ratio": (idn / nom).tolist(), "moving_share": moving.mean(axis=0).tolist(),
               "moving_ratio": (np.array(rms[robot.n:]) / np.array(rms[:robot.n])).tolist()}
        extra = r.beta_std[len(r.beta_std) - robot.n * (kw["load_friction"] + ("stribeck_velocity" in kw)):]
        if kw["load_friction"]:
            row["load_friction"] = r.load_friction.tolist()
            row["load_friction_std"] = extra[:robot.n].tolist()
        if "stribeck_velocity" in kw:
            row["stribeck"] = r.stribeck.tolist()
            row["stribeck_std"] = extra[robot.n * kw["load_friction"]:].tolist()
        out["variants"][label] = row
    return out


def table(doc: dict) -> str:
    joints = doc["joints"]
    lines = ["| terms | " + " | ".join(joints) + " |", "|---" * (len(joints) + 1) + "|"]
    nominal = doc["variants"][next(iter(doc["variants"]))]["validation_rms_nominal"]
    lines.append("| nominal model (N m) | " + " | ".join(f"{x:.2f}" for x in nominal) + " |")
    for label, row in doc["variants"].items():
        lines.append(f"| {label} | " + " | ".join(f"{100 * x:.1f} %" for x in row["ratio"]) + " |")
    lines.append(f"| the same, where the joint moves (\\|q̇\\| ≥ {MOVING} rad/s) | " + " | ".join(
        f"{100 * x:.1f} %" for x in row["moving_ratio"]) + " |")
    lines.append("| share of the samples where it moves | " + " | ".join(
        f"{100 * x:.0f} %" for x in row["moving_share"]) + " |")
    last = doc["variants"]["+ load-dependent Coulomb"]
    lines += ["", "Load-dependent friction found (share of the carried torque ± standard error; the plant's is 0.05 on "
              "every joint): " + ", ".join(f"{m:.3f} ± {s:.3f}" for m, s in zip(last["load_friction"],
                                                                                 last["load_friction_std"])) + "."]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="12 s + 8 s of data (a smoke test)")
    p.add_argument("--json", help="write the results here")
    p.add_argument("--write-docs", action="store_true", help="docs/bringup.md's table from the committed results")
    args = p.parse_args(argv)
    if args.write_docs and not args.json:
        from _results import write_sections

        write_sections(DOC, {"friction-terms": table(json.loads(RESULTS.read_text()))})
        return 0
    doc = run(args.quick)
    print(table(doc))
    if args.json:
        from _results import write_json

        write_json(Path(args.json), doc)
    if args.write_docs:
        from _results import write_sections

        write_sections(DOC, {"friction-terms": table(doc)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
