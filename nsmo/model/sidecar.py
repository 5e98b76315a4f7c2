"""The TOML sidecar beside a URDF (``arm.urdf`` + ``arm.toml``): what a URDF cannot hold.

Per-joint values are a number for every joint, a list in joint order, or a
``{joint = value}`` table (:func:`per_joint`).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import ConfigError, UnknownNameError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["SIDECAR_KEYS", "nonneg", "payload_inertia", "per_joint", "positive", "read_sidecar", "unit_sign"]

#: Keys accepted in a robot's TOML sidecar (and, for the per-joint ones, as keyword arguments).
SIDECAR_KEYS: dict[str, str] = {
    "name": "robot name shown in outputs (string)",
    "gravity": "gravity vector in the URDF's world frame, m/s^2 (3 numbers); default [0, 0, -9.81]",
    "end_effector": "name of the frame used as end effector (string); default: the last frame of the chain",
    "joints": "names of the joints to keep actuated (list of strings); default: every movable joint",
    "locked": "positions of the joints not kept, {joint = value} in rad or m; default 0 (clipped into limits)",
    "armature": "rotor inertia added to M's diagonal, kg m^2 (or kg for prismatic joints)",
    "viscous": "viscous friction coefficient F_v, N m s/rad; default: URDF <dynamics damping>",
    "coulomb": "Coulomb friction F_c, N m; default: URDF <dynamics friction>",
    "coulomb_velocity": "velocity v_c of the tanh smoothing of Coulomb friction, rad/s (one, or one per joint); default 0.01",
    "drive_gain": "joint torque per unit of logged motor current, N m/A (motor constant x gear ratio); for logs of currents",
    "torque_sign": "+1 or -1 per joint: sign from a logged torque or current to the URDF joint axis; default +1",
    "encoder_counts": "counts per revolution of the joint encoders (one number): the observer's design, estimate and "
                      "calibrate use it where --counts is not given; default 65536 (2^16)",
    "payload": "a load rigidly attached to a frame: {frame, mass (kg), com (m, in the frame), inertia (kg m^2 about "
               "the com, frame axes: 3 principal, 6 as ixx, ixy, ixz, iyy, iyz, izz, or 3x3)}",
}


def read_sidecar(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(path, "<file>", str(path), "an existing TOML sidecar file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(path, "<file>", str(path), f"valid TOML ({exc})") from None
    scenario = sorted(k for k in data if k in _SCENARIO_KEYS)
    if scenario:                      # a scenario saved where the URDF's sidecar is read: say so, and what to do
        raise ConfigError(path, scenario[0], data[scenario[0]],
                          f"a robot sidecar key; this file has the scenario keys {scenario}: it is an nsmo scenario, "
                          f"read as the sidecar of {path.with_suffix('.urdf').name} because of its name. Rename it "
                          f"(e.g. {path.stem}-scenario.toml) and run it with nsmo run --scenario")
    for key in data:
        if key not in SIDECAR_KEYS:
            raise ConfigError(path, key, data[key], "one of the sidecar keys " + ", ".join(SIDECAR_KEYS))
    return data


#: Top-level keys of a scenario file that no sidecar has (how a scenario in a sidecar's place is recognised).
_SCENARIO_KEYS = frozenset({"robot", "duration", "dt", "events", "reference", "protection", "observer", "controller",
                            "plant", "q0"})


def per_joint(value: Any, names: Sequence[str], key: str, source: Any, default: np.ndarray,
              check: Callable[[Any, str, Any], float] | None = None) -> np.ndarray:
    """Turn a scalar, a list in joint order, or a {joint: value} table into a per-joint array.

    Each value goes through ``check(value, key, source)`` (default :func:`nonneg`).
    """
    nonneg_ = check or nonneg
    n = len(names)
    out = default.astype(float).copy()
    if value is None:
        return out
    if isinstance(value, Mapping):
        for jname, val in value.items():
            if jname not in names:
                raise UnknownNameError("joint", f"{jname}' in '{key}' of '{source}", names)
            out[names.index(jname)] = nonneg_(val, f"{key}.{jname}", source)
        return out
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return np.full(n, nonneg_(value, key, source))
    if isinstance(value, (list, tuple, np.ndarray)) and len(value) == n:
        return np.array([nonneg_(v, f"{key}[{i}]", source) for i, v in enumerate(value)])
    raise ConfigError(source, key, value, f"a number, a list of {n} numbers (joints {list(names)}) or a {{joint = number}} table")


def nonneg(val: Any, key: str, source: Any) -> float:
    if isinstance(val, bool) or not isinstance(val, (int, float, np.floating, np.integer)):
        raise ConfigError(source, key, val, "a non-negative number")
    if not math.isfinite(val) or val < 0:
        raise ConfigError(source, key, val, "a finite non-negative number")
    return float(val)


def positive(val: Any, key: str, source: Any) -> float:
    """A finite positive number, or :class:`ConfigError`."""
    out = nonneg(val, key, source)
    if out == 0:
        raise ConfigError(source, key, val, "a positive number")
    return out


def unit_sign(val: Any, key: str, source: Any) -> float:
    """+1 or -1, or :class:`ConfigError`."""
    if isinstance(val, bool) or val not in (1, -1):
        raise ConfigError(source, key, val, "+1 or -1")
    return float(val)


def payload_inertia(spec: Any, source: Any, key: str = "payload"):
    """(frame, mass, com (3,), inertia (3, 3)) from a payload table; :class:`ConfigError` names the bad entry."""
    if not isinstance(spec, Mapping):
        raise ConfigError(source, key, spec, "a table {frame, mass, com, inertia}")
    unknown = sorted(set(spec) - {"frame", "mass", "com", "inertia"})
    if unknown:
        raise ConfigError(source, f"{key}.{unknown[0]}", spec[unknown[0]], "one of frame, mass, com, inertia")
    frame = spec.get("frame")
    if not isinstance(frame, str):
        raise ConfigError(source, f"{key}.frame", frame, "the name of the frame the load is attached to")
    mass = positive(spec.get("mass"), f"{key}.mass", source)
    try:
        com = np.array(spec.get("com", [0.0, 0.0, 0.0]), dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise ConfigError(source, f"{key}.com", spec.get("com"), "3 numbers (m, in the frame)") from None
    raw = spec.get("inertia", [0.0, 0.0, 0.0])
    try:
        arr = np.array(raw, dtype=float)
    except (TypeError, ValueError):
        arr = np.array([np.nan])
    if arr.shape == (3,):
        inertia = np.diag(arr)
    elif arr.shape == (6,):
        ixx, ixy, ixz, iyy, iyz, izz = arr
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    elif arr.shape == (3, 3):
        inertia = 0.5 * (arr + arr.T)
    else:
        inertia = np.full((3, 3), np.nan)
    if not (np.isfinite(com).all() and np.isfinite(inertia).all()) or np.linalg.eigvalsh(inertia).min() < -1e-12:
        raise ConfigError(source, f"{key}.inertia" if np.isfinite(com).all() else f"{key}.com", raw,
                          "finite values; inertia about the com positive semidefinite (3, 6 or 3x3 numbers)")
    p = np.sort(np.linalg.eigvalsh(inertia))           # a rigid body's principal moments: I1 + I2 >= I3
    if p[0] + p[1] < p[2] * (1 - 1e-9) - 1e-12:
        raise ConfigError(source, f"{key}.inertia", raw, f"the inertia of a rigid body: its principal moments "
                                                         f"{np.round(p, 9).tolist()} break I1 + I2 >= I3")
    return frame, mass, com, inertia
