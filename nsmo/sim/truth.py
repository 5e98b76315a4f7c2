"""A simulated plant that differs from the model: the true robot of a scenario's ``[plant]`` table.

The observer, the controller and identification use the nominal robot (the scenario's
``robot``); the simulation integrates the true one, which may

* come from another URDF (``urdf``, same joint names), or be the nominal robot with
* every body's mass and inertia scaled (``mass_scale``: a number or one per body, mass and
  rotational inertia together, as for a heavier link of the same shape),
* only the rotational inertia about the centre of mass scaled (``inertia_scale``),
* the centres of mass shifted (``com_shift``: one 3-vector in m for every body, or one per body),
* a payload attached (``payload = {frame, mass, com, inertia}``, as the sidecar key),
* other rotor inertia and friction (``armature``, ``viscous``, ``coulomb``: a number or one per
  joint, in the model's smooth form F_v q̇ + F_c tanh(q̇/v_c));
* brakes (``brake_torque``: each joint's holding torque, N m, default the effort limits; ``brake_delay``: from the
  request to holding, s, default 0.01), which stop category 0 and 1 engage (:meth:`nsmo.sim.plant.Plant.set_brake`).

The scenario's ``[friction]`` table (static friction, stiction) acts on top of it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .._toml import Reader
from ..errors import ConfigError, UnknownNameError

__all__ = ["PLANT_KEYS", "read_plant"]

PLANT_KEYS = {"urdf", "mass_scale", "inertia_scale", "com_shift", "payload", "armature", "viscous", "coulomb",
              "brake_torque", "brake_delay"}


def _per_body(r: Reader, key: str, n: int, positive: bool = True):
    v = r.vector(key, n, None, nonneg=True)
    if v is not None and positive and np.any(v <= 0):
        raise ConfigError(r.src, r.key(key), r.t[key], f"a positive number or {n} positive numbers (one per body)")
    return v


def read_plant(r: Reader, nominal, base_dir: Path) -> tuple[Any, dict]:
    """The true robot and a description of how it differs from the nominal one (for ``metrics.json``)."""
    from ..model import load_robot

    n, src = nominal.n, r.src
    robot = nominal
    desc: dict[str, Any] = {}
    if r.has("urdf"):
        path = Path(r.string("urdf"))
        path = path if path.is_absolute() else base_dir / path
        robot = load_robot(str(path), joints=list(nominal.joint_names), end_effector=nominal.end_effector)
        if robot.joint_names != nominal.joint_names:
            raise ConfigError(src, "plant.urdf", str(path), f"a robot with the joints {list(nominal.joint_names)}")
        desc["urdf"] = str(path)
    mass = _per_body(r, "mass_scale", n)
    inertia = _per_body(r, "inertia_scale", n)
    shift = None
    if r.has("com_shift"):
        raw = r.t["com_shift"]
        try:
            arr = np.array(raw, dtype=float)
            shift = np.broadcast_to(arr, (n, 3)).copy() if arr.shape in ((3,), (n, 3)) else None
        except (TypeError, ValueError):
            shift = None
        if shift is None or not np.isfinite(shift).all():
            raise ConfigError(src, "plant.com_shift", raw, f"a 3-vector in m, or {n} of them (one per body)")
    inertias = None
    if mass is not None or inertia is not None or shift is not None:
        inertias = []
        for j in range(1, robot.model.njoints):
            I = robot.model.inertias[j]
            ms = 1.0 if mass is None else mass[j - 1]
            s = ms * (1.0 if inertia is None else inertia[j - 1])
            lever = I.lever + (0.0 if shift is None else shift[j - 1])
            inertias.append(pin.Inertia(I.mass * ms, lever, I.inertia * s))
        for key, val in (("mass_scale", mass), ("inertia_scale", inertia), ("com_shift", shift)):
            if val is not None:
                desc[key] = val.tolist()
    brake = r.vector("brake_torque", n, None, nonneg=True)
    if brake is not None:
        if np.any(brake <= 0):
            raise ConfigError(src, "plant.brake_torque", r.t["brake_torque"], f"a positive torque or {n} (N m)")
        desc["brake_torque"] = brake.tolist()
    if r.has("brake_delay"):
        desc["brake_delay"] = r.number("brake_delay", nonneg=True)
    joint = {k: r.vector(k, n, None, nonneg=True) for k in ("armature", "viscous", "coulomb")}
    payload = r.t.get("payload")
    if inertias is not None or payload is not None or any(v is not None for v in joint.values()):
        try:
            robot = robot.modified(inertias=inertias, payload=payload, name=f"{nominal.name} (plant)", **joint)
        except ConfigError as exc:
            raise ConfigError(src, "plant." + exc.key, exc.value, exc.expected) from None
        except UnknownNameError as exc:                  # the payload's frame: name the file and key too
            raise ConfigError(src, "plant.payload.frame", exc.name, f"a frame of {nominal.name} "
                                                                   f"({', '.join(exc.known)})") from None
        desc.update({k: v.tolist() for k, v in joint.items() if v is not None})
        if payload is not None:
            desc["payload"] = robot.payload
    return robot, desc
