"""How far nsmo's model structure can follow the franka-sim FR3 of the bring-up test: the torque prediction error on a
recorded motion, per joint, as a share of the guessed model's, of (a) the model identified with tanh(q̇/v_c) (the
observers'), (b) the plant's own parameters in nsmo's structure (rigid bodies, rotor inertia, viscous and Coulomb
friction F_c tanh(q̇/v_c)), (c) the same with MuJoCo's own friction force in place of the Coulomb term, and (d) the
model identified with the stick–slip law F_c sat((q̇ + T_s q̈)/v_c) (``nsmo identify --stick-lead auto``; the
prediction's, not the observers'), with each fit's friction and rotor inertia over the plant's.

    pytest tests/live/test_franka.py -k bring_up --basetemp=DIR       # keeps DIR/test_the_bring_up_through_the_0
    python benchmarks/fr3_friction_floor.py DIR/test_the_bring_up_through_the_0 --franka FRANKA_PYTHON [--write-docs]

The plant's parameters come from the MJCF the launcher served (its inertias, the payload merged into link7, each
joint's armature, damping and ``frictionloss``); MuJoCo's friction force is its ``qfrc_constraint`` from
``mj_inverse`` at each recorded state (the acceleration the forward difference of the recorded velocity, as MuJoCo's
Euler step makes it), low-passed as the samples are. What (b) leaves and (c) does not is MuJoCo's ``frictionloss``:
a soft constraint whose force depends on the acceleration as well as the velocity (docs/live.md). Results in
benchmarks/results/fr3_friction_floor.json.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import tomllib
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
RESULTS = ROOT / "benchmarks" / "results" / "fr3_friction_floor.json"
DOC = ROOT / "docs" / "live.md"

#: Run in franka-sim's interpreter: the plant's parameters and MuJoCo's friction force on the log's states.
_PLANT = r"""
import json, sys
import mujoco, numpy as np
xml, log, out = sys.argv[1:4]
m = mujoco.MjModel.from_xml_path(xml)
m.opt.timestep = 1e-3
d = mujoco.MjData(m)

def body(name):
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
    R = np.zeros(9); mujoco.mju_quat2Mat(R, m.body_iquat[b])
    R = R.reshape(3, 3)
    return m.body_mass[b], m.body_ipos[b].copy(), R @ np.diag(m.body_inertia[b]) @ R.T, b

def about_origin(mass, c, Ic):               # Pinocchio's order: m, m c, I about the frame's origin (xx xy yy xz yz zz)
    I = Ic + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return [mass, *(mass * c), I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]]

links = []
for i in range(1, 8):
    mass, c, Ic, b = body(f"link{i}")
    p = about_origin(mass, c, Ic)
    if i == 7 and mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload") >= 0:
        mp, cp, Ip, bp = body("payload")
        assert m.body_parentid[bp] == b and np.allclose(m.body_quat[bp], [1, 0, 0, 0])
        p = list(np.add(p, about_origin(mp, m.body_pos[bp] + cp, Ip)))
    links.append(p)
L = np.genfromtxt(log, delimiter=",", names=True)
t = L["t"]
q = np.column_stack([L[f"qjoint{i}"] for i in range(1, 8)])
v = np.column_stack([L[f"vjoint{i}"] for i in range(1, 8)])
fr = np.zeros((len(t) - 1, 7))
for k in range(len(t) - 1):
    d.qpos[:7], d.qvel[:7] = q[k], v[k]
    d.qacc[:7] = (v[k + 1] - v[k]) / (t[k + 1] - t[k])
    mujoco.mj_inverse(m, d)
    fr[k] = -d.qfrc_constraint[:7]            # the torque the friction takes (the drives must add it)
json.dump({"links": [list(map(float, p)) for p in links], "armature": m.dof_armature[:7].tolist(),
           "damping": m.dof_damping[:7].tolist(), "frictionloss": m.dof_frictionloss[:7].tolist(),
           "t": t[:-1].tolist(), "friction": fr.tolist()}, open(out, "w"))
"""


def plant(folder: Path, franka: str, log: Path) -> dict:
    """The plant of the bring-up's drives (the MJCF of a server without pushes) and MuJoCo's friction on ``log``."""
    scenes = {p.stem.removeprefix("scene-"): json.loads(p.read_text()) for p in folder.glob("scene-*.json")}
    host = next(h for h, s in scenes.items() if "pushes" not in s and "obstacles" not in s)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "plant.json"
        subprocess.run([franka, "-c", _PLANT, str(folder / f"fr3-{host}.xml"), str(log), str(out)], check=True)
        return json.loads(out.read_text())


def measure(folder: Path, franka: str) -> dict:
    import nsmo
    from nsmo._signal import lowpass
    from nsmo.identify import samples_from_log, standard_parameters
    from nsmo.identify.fit import stack_samples
    from nsmo.io import prepare_log

    log = folder / "drive-other" / "log.csv"
    P = plant(folder, franka, log)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
        guess = nsmo.load_robot(str(folder / "fr3.urdf"))
    n = guess.n
    pieces = prepare_log(log, guess, max_gap=20)
    samples = [samples_from_log(p) for p in pieces]
    Y, tau = stack_samples(guess, samples)
    pi_true = np.concatenate([np.concatenate(P["links"]), P["armature"], P["damping"], P["frictionloss"], np.zeros(n)])

    def rms(res):
        return np.sqrt((res.reshape(-1, n) ** 2).mean(axis=0))

    nominal = rms(tau - Y @ standard_parameters(guess))
    structure = rms(tau - Y @ pi_true)
    no_coulomb = pi_true.copy()
    no_coulomb[12 * n:13 * n] = 0.0                  # the Coulomb term out, MuJoCo's friction force in
    fr = np.array(P["friction"])
    oracle = []
    for p, s in zip(pieces, samples):
        on_grid = np.column_stack([np.interp(p.t, P["t"], fr[:, j]) for j in range(n)])
        filt = lowpass(on_grid, p.rate, s.cutoff_hz, 4)
        oracle.append(np.column_stack([np.interp(s.t, p.t, filt[:, j]) for j in range(n)]))
    mujoco_friction = rms(tau - Y @ no_coulomb - np.concatenate(oracle).reshape(-1))
    report = json.loads((folder / "id" / "report.json").read_text())
    stick = json.loads((folder / "id-stick" / "report.json").read_text())
    plant_joint = {"coulomb": P["frictionloss"], "viscous": P["damping"], "armature": P["armature"]}

    def found(fit):                      # each identified joint parameter over the plant's
        files = json.loads((folder / fit / "report.json").read_text())["files"]
        side = tomllib.loads((folder / fit / files["sidecar"]).read_text())
        return {k: (np.array(side[k]) / np.array(v)).tolist() for k, v in plant_joint.items()}

    return {"joints": list(guess.joint_names), "nominal_rms": nominal.tolist(),
            "identified": report["validation"]["ratio"],
            "identified_stick_slip": stick["validation"]["ratio"],
            "stick_lead": stick["friction"]["stick_lead"], "stick_velocity": stick["friction"]["coulomb_velocity"],
            "over_plant": {"tanh": found("id"), "stick_slip": found("id-stick")},
            "plant_in_nsmo_structure": (structure / nominal).tolist(),
            "plant_with_mujoco_friction": (mujoco_friction / nominal).tolist(),
            "command": "python benchmarks/fr3_friction_floor.py BRINGUP_DIR --franka FRANKA_PYTHON --write-docs"}


def table(doc: dict) -> str:
    head = "| validation motion, share of the guessed model's RMS error | " + " | ".join(
        f"joint {j + 1}" for j in range(len(doc["joints"]))) + " |"
    rows = [("the guessed model (N m)", doc["nominal_rms"], "{:.3f}"),
            ("identified with tanh (the observers' model)", doc["identified"], "{:.3f}"),
            ("the plant's parameters, nsmo's friction", doc["plant_in_nsmo_structure"], "{:.3f}"),
            ("the plant's parameters, MuJoCo's friction", doc["plant_with_mujoco_friction"], "{:.3f}"),
            ("identified with the stick-slip law", doc["identified_stick_slip"], "{:.3f}"),
            ("its lead T_s (ms)", [1e3 * x for x in doc["stick_lead"]], "{:.1f}"),
            ("its velocity v_c (mrad/s)", [1e3 * x for x in doc["stick_velocity"]], "{:.2f}")]
    names = {"coulomb": "Coulomb level", "viscous": "viscous friction", "armature": "rotor inertia"}
    rows += [(f"{names[k]}, identified / the plant's: {fit.replace('_', '-')}", doc["over_plant"][fit][k], "{:.2f}")
             for k in names for fit in ("tanh", "stick_slip")]
    lines = [head, "|---" * (len(doc["joints"]) + 1) + "|"]
    lines += ["| " + name + " | " + " | ".join(fmt.format(x) for x in vals) + " |" for name, vals, fmt in rows]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="a bring-up test's folder (test_the_bring_up_through_the_0)")
    ap.add_argument("--franka", required=True, help="franka-sim's interpreter (it has MuJoCo)")
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from _results import write_json, write_sections

    doc = measure(args.folder, args.franka)
    write_json(RESULTS, doc)
    print(table(doc))
    if args.write_docs:
        write_sections(DOC, {"live:friction-floor": table(doc)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
