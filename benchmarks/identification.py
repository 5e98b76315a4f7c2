"""Identification end to end on a simulated UR5 whose plant differs from its URDF.

    python benchmarks/identification.py [--quick] [--json benchmarks/results/identification.json]

The plant (a `[plant]` table): every link 10 % heavier (mass and inertia), a 1 kg payload 5 cm
beyond the flange (tool0), rotor inertia 0.1–0.5 kg m², Coulomb friction 1–3 N m; 2^16-count
encoders at 1 kHz. The arm runs, under nsmo's own controller (nominal model), a 30 s
`nsmo excite` trajectory, then a different 20 s one for validation; the logs are what a real
arm would record (encoder reading, applied torque). Then:

* the excitation's condition number against a single-frequency sinusoid's within the same bounds;
* `identify(..., method)` for ols, wls and consistent: torque prediction RMS per joint on the
  validation run, identified against nominal (target ≤ 5 % on every joint, or ≤ 0.1 N m), and
  whether every body's pseudo-inertia is positive semidefinite;
* payload mode (the arm known, the payload not): mass (target within 2 %) and centre of mass
  (within 5 mm);
* the time of identifying 60 s of such data (target ≤ 30 s, SDP included; wall-clock, this machine).

Deterministic except the timing.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import nsmo
from nsmo.identify import identify, samples_from_log
from nsmo.identify.excite import excite, sinusoid_condition, write_trajectory
from nsmo.report.experiment import run_log
from nsmo.report.identification import prediction_rms
from nsmo.sim import load_scenario, run_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import write_json  # noqa: E402

POSE = [0.0, -1.2, 1.2, -1.5, -1.5, 0.0]
PLANT = dict(mass_scale=1.1, armature=[0.5, 0.5, 0.3, 0.1, 0.1, 0.1], coulomb=[3.0, 3.0, 2.0, 1.0, 1.0, 1.0])
PAYLOAD = dict(frame="tool0", mass=1.0, com=[0.0, 0.0, 0.05], inertia=[0.001, 0.001, 0.001])
SCENARIO = """name = "{name}"
robot = "ur5"
duration = {duration}
substeps = 2
[reference]
kind = "trajectory"
file = "{file}"
[protection]
strategy = 0
tau_s = 1000.0
[plant]
mass_scale = {mass_scale}
armature = {armature}
coulomb = {coulomb}
payload = {{ frame = "{frame}", mass = {mass}, com = {com}, inertia = {inertia} }}
"""


def simulate(robot, traj, name: str, folder: Path):
    """Run the trajectory on the plant under nsmo's controller; return the log a real arm would record."""
    csv = write_trajectory(traj, robot.joint_names, folder / f"{name}.csv")
    (folder / f"{name}.toml").write_text(SCENARIO.format(name=name, duration=traj.period, file=csv.name, **PLANT,
                                                         **PAYLOAD))
    sc = load_scenario(folder / f"{name}.toml")
    return run_log(run_scenario(sc, protected=False), robot.joint_names)


def known_arm(robot):
    """The plant without its payload: what payload mode assumes known."""
    import pinocchio as pin

    inertias = [pin.Inertia(I.mass * 1.1, I.lever, I.inertia * 1.1) for I in list(robot.model.inertias)[1:]]
    return robot.modified(inertias=inertias, armature=PLANT["armature"], coulomb=PLANT["coulomb"])


def run(quick: bool = False) -> dict:
    robot = nsmo.load_robot("ur5")
    q0 = np.array(POSE)
    dur, vdur, it = (12.0, 8.0, 15) if quick else (30.0, 20.0, 40)
    t0 = time.perf_counter()
    traj, cond = excite(robot, dur, harmonics=5, q0=q0, iterations=it)
    vtraj, _ = excite(robot, vdur, harmonics=4, q0=q0, max_excursion=0.8, iterations=max(10, it // 2), seed=3)
    excite_s = time.perf_counter() - t0
    out = {"excitation": {"duration_s": dur, "condition_number": cond,
                          "sinusoid_condition_number": sinusoid_condition(robot, dur, q0=q0), "optimize_s": excite_s}}
    with tempfile.TemporaryDirectory() as d:
        ident_log = simulate(robot, traj, "excite", Path(d))
        valid_log = simulate(robot, vtraj, "valid", Path(d))
    S, V = samples_from_log(ident_log), samples_from_log(valid_log)
    out["methods"] = {}
    for method in ("ols", "wls", "consistent"):
        t0 = time.perf_counter()
        r = identify(robot, [S], method=method)
        took = time.perf_counter() - t0
        nom, idn, _, _ = prediction_rms(robot, r, [V])
        out["methods"][method] = {"validation_rms_nominal": nom.tolist(), "validation_rms_identified": idn.tolist(),
                                  "ratio": (idn / nom).tolist(), "pseudo_inertia_min_eig": r.pseudo_inertia_min_eig,
                                  "seconds": took}
    arm = known_arm(robot)
    r = identify(arm, [S], method="consistent", payload="tool0")
    out["payload"] = {"mass": r.payload["mass"], "com": r.payload["com"],
                      "mass_error_pct": abs(r.payload["mass"] - PAYLOAD["mass"]) / PAYLOAD["mass"] * 100,
                      "com_error_mm": float(np.linalg.norm(np.array(r.payload["com"]) - PAYLOAD["com"]) * 1e3)}
    if not quick:
        traj60, _ = excite(robot, 60.0, harmonics=5, q0=q0, iterations=it)
        with tempfile.TemporaryDirectory() as d:
            log60 = simulate(robot, traj60, "excite60", Path(d))
        t0 = time.perf_counter()
        identify(robot, [samples_from_log(log60)], method="consistent")
        out["identify_60s_seconds"] = time.perf_counter() - t0
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/identification.json"))
    ap.add_argument("--quick", action="store_true", help="shorter trajectories, no 60 s timing")
    args = ap.parse_args(argv)
    res = run(args.quick)
    e = res["excitation"]
    print(f"excitation {e['duration_s']:g} s: condition number {e['condition_number']:.4g}; a single-frequency sinusoid "
          f"within the same bounds {e['sinusoid_condition_number']:.4g} ({e['sinusoid_condition_number'] / e['condition_number']:.3g} x)")
    for method, r in res["methods"].items():
        print(f"{method:10s} validation RMS identified / nominal per joint {np.round(r['ratio'], 4).tolist()}; "
              f"identified {np.round(r['validation_rms_identified'], 4).tolist()} N m; "
              f"min pseudo-inertia eigenvalue {min(r['pseudo_inertia_min_eig']):.3g}; {r['seconds']:.1f} s")
    p = res["payload"]
    print(f"payload mode: mass {p['mass']:.4f} kg ({p['mass_error_pct']:.2f} %), com {np.round(p['com'], 4).tolist()} m "
          f"({p['com_error_mm']:.2f} mm off)")
    if "identify_60s_seconds" in res:
        print(f"identify (consistent) on 60 s of 6-joint 1 kHz data: {res['identify_60s_seconds']:.1f} s on this machine")
    if not args.quick:
        write_json(args.json, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
