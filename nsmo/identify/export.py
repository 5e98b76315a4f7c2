"""The identified model written as a URDF + TOML sidecar pair that ``nsmo.Robot.from_urdf`` loads.

The URDF is the original with, for every actuated joint, its child link's ``<inertial>``
set to the identified body (mass, centre of mass, inertia about it) and the ``<inertial>`` of
the links rigidly attached to that link removed (their mass is part of the identified body;
the regressor cannot tell them apart). Mesh file names become absolute paths, so the copy
draws from anywhere. The sidecar carries the identified armature, viscous and Coulomb
friction (and, in payload mode, the payload), plus what the robot was loaded with (joints
kept, end effector, gravity, drive gains).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .._toml import dumps
from ..errors import IdentificationError, NsmoError
from ..model.urdf import resolve_mesh_path
from .regressor import INERTIAL

__all__ = ["sidecar_doc", "write_model"]


def sidecar_doc(robot, drive_gain=None) -> dict:
    """The robot's sidecar keys but its friction and rotor inertia (name, gravity, end effector, joints kept,
    Coulomb smoothing, drive gains — ``drive_gain`` in place of its own where given —, torque signs, encoder)."""
    doc = {"name": robot.name, "gravity": robot.gravity_vector.tolist(), "end_effector": robot.end_effector}
    if robot.locked is not None:
        doc["joints"] = list(robot.joint_names)
    doc["coulomb_velocity"] = _per_joint_doc(robot.coulomb_velocity)
    gain = robot.drive_gain if drive_gain is None else np.asarray(drive_gain, dtype=float)
    if np.isfinite(gain).all():
        doc["drive_gain"] = gain.tolist()
    if np.any(robot.torque_sign != 1):
        doc["torque_sign"] = robot.torque_sign.astype(int).tolist()
    if robot.encoder_counts is not None:
        doc["encoder_counts"] = robot.encoder_counts
    return doc


def _per_joint_doc(x: np.ndarray):
    """One number if every joint has it, else the list."""
    return float(x[0]) if np.all(x == x[0]) else x.tolist()


def _sidecar(robot, ident) -> dict:
    n = robot.n
    doc = sidecar_doc(robot)
    if ident.payload is None:
        if ident.coulomb_velocity is not None:           # the v_c the fit used (perhaps chosen from the data)
            doc["coulomb_velocity"] = _per_joint_doc(ident.coulomb_velocity)
        o = 10 * n
        doc["armature"] = ident.pi[o:o + n].tolist()
        doc["viscous"] = ident.pi[o + n:o + 2 * n].tolist()
        doc["coulomb"] = ident.pi[o + 2 * n:o + 3 * n].tolist()
    else:
        doc.update(armature=robot.armature.tolist(), viscous=robot.viscous.tolist(), coulomb=robot.coulomb.tolist(),
                   payload=ident.payload)
    return doc


def _inertial(p) -> ET.Element:
    m = float(p[0])
    c = np.asarray(p[1:4]) / m
    I_o = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    I_c = I_o - m * (c @ c * np.eye(3) - np.outer(c, c))
    el = ET.Element("inertial")
    ET.SubElement(el, "origin", {"xyz": " ".join(repr(float(x)) for x in c), "rpy": "0 0 0"})
    ET.SubElement(el, "mass", {"value": repr(m)})
    ET.SubElement(el, "inertia", {k: repr(float(v)) for k, v in zip(
        ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), (I_c[0, 0], I_c[0, 1], I_c[0, 2], I_c[1, 1], I_c[1, 2], I_c[2, 2]))})
    return el


def write_model(robot, ident, out_dir: str | Path, name: str) -> tuple[Path, Path]:
    """Write ``out_dir/<name>.urdf`` and ``out_dir/<name>.toml`` from an :class:`~nsmo.identify.Identification`,
    then load them back with the checks of :meth:`nsmo.Robot.from_urdf`.

    Raises:
        IdentificationError: The estimate is not a robot nsmo (or Pinocchio) would load (an OLS/WLS fit whose
            bodies are not physical, a payload the logs do not show); written into ``out_dir`` only as far as the
            check, which is why callers write into a temporary folder (:func:`nsmo.report.folder.atomic_folder`).
    """
    out = Path(out_dir)
    if ident.robot is None:
        why = "; ".join(ident.notes)
        advice = ident.method != "consistent" and "--method consistent" not in why
        raise IdentificationError(f"the {ident.method} estimate is not a physical robot ({why}); nothing was "
                                  "written" + (": use --method consistent" if advice else ""))
    root = ET.parse(robot.source).getroot()
    links = {link.get("name"): link for link in root.iter("link")}
    if ident.payload is None:
        model = robot.model
        n = robot.n
        for jb in range(n):
            jid = jb + 1
            child = robot.link_names[jb]
            attached = [f.name for f in model.frames if f.parentJoint == jid and str(f.type) == "BODY" and f.name != child]
            for lk in attached:
                el = links.get(lk)
                if el is not None and el.find("inertial") is not None:
                    el.remove(el.find("inertial"))
            el = links[child]
            if el.find("inertial") is not None:
                el.remove(el.find("inertial"))
            el.insert(0, _inertial(ident.pi[10 * jb:10 * jb + 10]))
    for mesh in root.iter("mesh"):
        path = resolve_mesh_path(mesh.get("filename", ""), robot.source.parent, robot.package_dirs)
        if path is not None:
            mesh.set("filename", str(Path(path).resolve()))
    urdf = out / f"{name}.urdf"
    ET.ElementTree(root).write(urdf, encoding="unicode", xml_declaration=False)
    params = ", ".join(INERTIAL)
    side = out / f"{name}.toml"
    side.write_text(dumps(_sidecar(robot, ident), header=(
        f"Identified by nsmo identify ({ident.method}) from the model of {robot.source}.\n"
        f"Inertial parameters per body ({params}) are in {urdf.name}.")))
    from ..model import Robot

    try:                                       # what a user will do next: load it
        Robot.from_urdf(urdf)
    except NsmoError as exc:
        raise IdentificationError(f"the {ident.method} estimate does not load as a robot ({exc})" +
                                  ("" if ident.method == "consistent" else ": use --method consistent")) from None
    return urdf, side
