"""The outputs of ``nsmo identify``: the identified URDF + sidecar, ``report.json``, a table and a figure.

Written whole or not at all into the output folder:

* ``<name>.urdf``, ``<name>.toml`` — the identified model (:func:`nsmo.identify.export.write_model`);
* ``report.json`` — method; per joint the torque prediction RMS of the nominal and the identified
  model on the identification data and on the validation data; the base regressor's condition
  number; the base parameters with standard errors and what each combines; unidentifiable
  parameters; payload; the bodies' smallest pseudo-inertia eigenvalues; notes;
* ``fig_torque.png`` — measured against predicted torque per joint (validation data if given).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..identify.export import write_model
from ..identify.fit import load_friction_columns, stack_samples, stribeck_columns
from ..identify.regressor import with_coulomb_velocity, with_stick_slip
from ._figure import LABEL, LEGEND, save, subplots
from .folder import atomic_folder

__all__ = ["excitation_file", "excitation_text", "identification_report", "prediction_rms", "report_table", "torque_predictions",
           "write_identification"]


def torque_predictions(robot, ident, samples, *, robot_model: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The measured torque, the nominal model's and the identified model's on ``samples``, each (T, n): the
    identified prediction with every term fitted (the stick–slip law if it was, torque offsets, load-dependent and
    Stribeck friction), or with ``robot_model`` only what the identified robot model has, what nsmo's observers and
    controller compute (F_c tanh(q̇/v_c), no offsets)."""
    Y, tau = stack_samples(robot, samples)
    n = robot.n
    if ident.payload is None:
        fit = robot                                  # the model the fit used: its v_c may be chosen from the data
        if ident.coulomb_velocity is not None and np.any(ident.coulomb_velocity != robot.coulomb_velocity):
            fit = robot.modified(coulomb_velocity=ident.coulomb_velocity)
        if ident.stick_lead is not None and not robot_model:
            Yf = with_stick_slip(Y, samples, fit.coulomb_velocity, ident.stick_lead)
        else:
            Yf = Y if fit is robot else with_coulomb_velocity(Y, samples, fit.coulomb_velocity)
        pi = ident.pi
        if robot_model:
            pi = pi.copy()
            pi[13 * n:] = 0.0                        # the offsets: in the prediction, not in the model
            return tau.reshape(-1, n), (Y @ ident.pi_nominal).reshape(-1, n), (Yf @ pi).reshape(-1, n)
        nominal, pred = Y @ ident.pi_nominal, Yf @ pi
        if ident.load_friction is not None:          # μ |τ| tanh(q̇/v_c), from the measured torque
            pred = pred + load_friction_columns(fit, samples, tau)[:, :n] @ ident.load_friction
        if ident.stribeck is not None:               # ΔF_s exp(−(q̇/v_s)²) tanh(q̇/v_c)
            pred = pred + stribeck_columns(fit, samples, ident.stribeck_velocity) @ ident.stribeck
    else:
        from ..identify.regressor import standard_parameters

        nominal = Y @ standard_parameters(robot)
        pred = Y @ standard_parameters(ident.robot) if ident.robot is not None else nominal
    return tau.reshape(-1, n), nominal.reshape(-1, n), pred.reshape(-1, n)


def prediction_rms(robot, ident, samples, *, robot_model: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                               np.ndarray]:
    """(nominal RMS, identified RMS) per joint on ``samples``, and the measured and identified torques
    (``robot_model``: :func:`torque_predictions`)."""
    meas, nominal, pred = torque_predictions(robot, ident, samples, robot_model=robot_model)

    def rms(x):
        return np.sqrt(((meas - x) ** 2).mean(axis=0))

    return rms(nominal), rms(pred), meas, pred


def identification_report(robot, ident, samples, validation=None) -> dict:
    """The content of ``report.json``."""
    nom_i, id_i, _, _ = prediction_rms(robot, ident, samples)
    out = {"robot": robot.name, "method": ident.method, "joints": list(robot.joint_names),
           "identification": {"logs": [s.source for s in samples], "samples": int(sum(len(s) for s in samples)),
                              "cutoff_hz": samples[0].cutoff_hz, "decimation": samples[0].step,
                              "rms_nominal": nom_i.tolist(), "rms_identified": id_i.tolist()},
           "condition_number": ident.condition_number}
    if ident.payload is None and ident.coulomb_velocity is not None:
        out["friction"] = {"law": "tanh" if ident.stick_lead is None else "stick-slip",
                           "coulomb_velocity": ident.coulomb_velocity.tolist(),
                           "stick_lead": None if ident.stick_lead is None else ident.stick_lead.tolist()}
    if validation:
        nom_v, id_v, _, _ = prediction_rms(robot, ident, validation)
        out["validation"] = {"logs": [s.source for s in validation], "rms_nominal": nom_v.tolist(),
                             "rms_identified": id_v.tolist(), "ratio": (id_v / np.maximum(nom_v, 1e-300)).tolist()}
        if ident.payload is None:                    # what the observers compute: the robot model alone
            _, id_m, _, _ = prediction_rms(robot, ident, validation, robot_model=True)
            out["validation"]["ratio_robot_model"] = (id_m / np.maximum(nom_v, 1e-300)).tolist()
    if ident.base is not None:
        base = ident.base
        combos = dict(zip((ident.names[i] for i in base.independent), base.combinations()))
        fitted = ident.beta_names or [ident.names[i] for i in base.independent]
        out["base_parameters"] = [{"name": nm, "combines": combos.get(nm, nm), "value": float(v), "std_error": float(e)}
                                  for nm, v, e in zip(fitted, ident.beta, ident.beta_std)]
        out["unidentifiable"] = [ident.names[i] for i in base.unidentifiable]
        out["standard_parameters"] = {nm: [float(v), float(v0)] for nm, v, v0 in zip(ident.names, ident.pi, ident.pi_nominal)}
    else:
        out["payload"] = ident.payload
        out["payload_parameters"] = [{"name": nm, "value": float(v), "std_error": float(s)}
                                     for nm, v, s in zip(ident.names, ident.beta, ident.beta_std)]
    out["pseudo_inertia_min_eig"] = ident.pseudo_inertia_min_eig
    out["physically_consistent"] = bool(min(ident.pseudo_inertia_min_eig) >= -1e-9)
    out["notes"] = ident.notes
    return out


def report_table(report: dict, ident=None, out=None) -> str:
    """The per-joint table ``nsmo identify`` prints; with ``ident`` (the result) also its payload and notes, and with
    ``out`` the files written there."""
    val = report.get("validation")
    hdr = f"{'joint':24s} {'ident. nominal':>14s} {'ident. identified':>17s}"
    if val:
        hdr += f" {'valid. nominal':>14s} {'valid. identified':>17s} {'ratio':>6s}"
    lines = ["torque prediction RMS, N m (N for prismatic joints)", hdr, "-" * len(hdr)]
    for i, j in enumerate(report["joints"]):
        row = f"{j:24s} {report['identification']['rms_nominal'][i]:14.4f} {report['identification']['rms_identified'][i]:17.4f}"
        if val:
            row += f" {val['rms_nominal'][i]:14.4f} {val['rms_identified'][i]:17.4f} {val['ratio'][i]:6.3f}"
        lines.append(row)
    if val and "ratio_robot_model" in val:
        lines.append("ratio of the identified robot model alone (F_c tanh(v/v_c), no offsets or extra terms: what "
                     "the observers compute): " + ", ".join(f"{r:.3f}" for r in val["ratio_robot_model"]))
    lines.append(f"condition number of the base regressor (unit columns): {report['condition_number']:.4g}; "
                 f"physically consistent: {report['physically_consistent']}")
    if ident is not None and ident.payload is not None:
        p = ident.payload
        lines.append(f"payload on {p['frame']}: mass {p['mass']:.4f} kg, com {[round(c, 4) for c in p['com']]} m")
    lines += [f"note: {note}" for note in (ident.notes if ident is not None else [])]
    if out is not None:
        lines.append(f"wrote {out}/: {report['files']['urdf']}, {report['files']['sidecar']}, report.json, "
                     "fig_torque.png")
    return "\n".join(lines)


def _figure(robot, ident, samples, path: Path, title: str) -> None:
    meas, nominal, pred = torque_predictions(robot, ident, samples)
    t = np.concatenate([s.t for s in samples])
    fig, axes = subplots(robot.n, 1, height=1.8)
    for i, j in enumerate(robot.joint_names):
        a = axes[i, 0]
        a.plot(t, meas[:, i], color="k", lw=0.9, label="measured")
        a.plot(t, nominal[:, i], color="0.55", lw=0.8, ls=":", label="nominal model (the URDF)")
        a.plot(t, pred[:, i], color="tab:red", lw=0.8, ls="--", label="identified model")
        a.set_ylabel(f"{j}\n[{robot.units[i]['tau']}]", fontsize=LABEL)
    axes[0, 0].legend(fontsize=LEGEND, loc="upper right", ncol=3)
    save(fig, path, title)


def write_identification(robot, ident, samples, out_dir, *, validation=None, name: str | None = None) -> dict:
    """Write every output into ``out_dir``; returns the report."""
    report = identification_report(robot, ident, samples, validation)
    name = name or f"{Path(robot.source).stem}_identified"
    with atomic_folder(out_dir) as tmp:
        urdf, side = write_model(robot, ident, tmp, name)
        report["files"] = {"urdf": urdf.name, "sidecar": side.name}
        (tmp / "report.json").write_text(json.dumps(report, indent=2))
        which = validation or samples
        _figure(robot, ident, which, tmp / "fig_torque.png",
                f"Measured and predicted torque ({'validation' if validation else 'identification'} data)")
    return report


def drive_gains_text(robot, unloaded, loaded, load: dict, out_dir) -> str:
    """``nsmo identify --drive-gains``: the gains from a known load (:func:`nsmo.identify.drive.identify_drive_gains`)
    written to ``out_dir`` as a sidecar (``<urdf stem>.toml``, the robot's keys with the new ``drive_gain``) and
    ``drive_gains.json``; returns the table printed."""
    from .._toml import dumps
    from ..identify.drive import identify_drive_gains
    from ..identify.export import sidecar_doc

    res = identify_drive_gains(robot, unloaded, loaded, load)
    side = f"{Path(robot.source).stem}.toml"
    doc = {**sidecar_doc(robot, res.gain), "armature": robot.armature.tolist(), "viscous": robot.viscous.tolist(),
           "coulomb": robot.coulomb.tolist()}
    with atomic_folder(out_dir) as tmp:
        (tmp / side).write_text(dumps(doc, header="Drive gains identified by nsmo identify --drive-gains from logs "
                                                  f"without and with a known {load['mass']:g} kg load."))
        (tmp / "drive_gains.json").write_text(json.dumps({**res.to_dict(), "load": load}, indent=2))
    lines = [f"{'joint':22s} {'nominal':>9s} {'identified':>11s} {'std':>8s} {'ratio':>7s}"]
    for i, name in enumerate(robot.joint_names):
        lines.append(f"{name:22s} {res.nominal[i]:9.4g} {res.gain[i]:11.4g} {res.gain_std[i]:8.2g} {res.scale[i]:7.3f}")
    lines += [f"note: {n}" for n in res.notes]
    lines.append(f"wrote {Path(out_dir) / side} (drive_gain; the rest as the robot's) and drive_gains.json")
    return "\n".join(lines)


def excitation_file(path: Path) -> bool:
    """Whether ``path`` is a trajectory ``nsmo excite`` wrote (a header of t and q., v., a. columns only, in that
    order): a file it may replace without ``--force``; a recorded log (torques, currents) is not."""
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as fh:
            cells = fh.readline().strip().split(",")
    except OSError:
        return False
    n = (len(cells) - 1) // 3
    kinds = [c.partition(".")[0] for c in cells[1:]]
    return cells[0] == "t" and n > 0 and len(cells) == 3 * n + 1 and kinds == ["q"] * n + ["v"] * n + ["a"] * n


def excitation_text(robot, traj, cond: float, base: float, out, rate: float, moved=None) -> str:
    """What ``nsmo excite`` prints: the start pose where it was chosen (``moved``: the joints
    :func:`~nsmo.identify.excite.start_pose` put in the middle of their range), the condition number against a
    single sinusoid's, the largest excursion and speed, the file, and how a scenario reads it."""
    q, v, _ = traj.sample(np.linspace(0, traj.period, 2001))
    pose = "" if moved is None else (
        f"start pose {np.round(q[0], 4).tolist()}: neutral" + (f", the middle of the range on {moved} (neutral "
        "is outside their limits)" if moved else "") + "; --pose to choose\n")
    if base > 1e8:        # numerically singular: a single frequency cannot separate every base parameter
        against = ("a single-frequency sinusoid within the same bounds cannot identify every base parameter: "
                   f"its condition number, {base:.3g}, is that of a singular matrix")
    elif base >= cond:
        against = f"{base / cond:.1f} times lower than a single-frequency sinusoid's within the same bounds, {base:.4g}"
    else:
        against = (f"{cond / base:.1f} times HIGHER than a single-frequency sinusoid's within the same bounds, "
                   f"{base:.4g}: give more --iterations or --harmonics")
    return (f"{pose}condition number of the base regressor: {cond:.4g} ({against})\n"
            f"largest excursion {np.round(np.abs(q - q[0]).max(axis=0), 3).tolist()}, "
            f"largest speed {np.round(np.abs(v).max(axis=0), 3).tolist()}\n"
            f"wrote {out}: t, q.<joint>, v.<joint>, a.<joint> at {rate:g} Hz; in a scenario:\n"
            f"  [reference]\n  kind = \"trajectory\"\n  file = \"{Path(out).name}\"")
