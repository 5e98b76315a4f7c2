"""Reading a URDF for Pinocchio: joint types, ``<dynamics>``, meshes, normalization.

Continuous joints become revolute joints with unbounded limits, so that every joint has
one coordinate (an angle, not a cos/sin pair); floating and planar joints are refused.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from ..errors import UrdfError

__all__ = ["resolve_mesh_path"]

_MOVABLE = ("revolute", "continuous", "prismatic")
_FLOATING = ("floating", "planar")


@dataclass(frozen=True)
class _UrdfJoint:
    name: str
    type: str
    damping: float
    friction: float


@dataclass(frozen=True)
class _ParsedUrdf:
    """A URDF read and normalized for Pinocchio (continuous joints made revolute)."""

    xml: str
    robot_name: str
    joints: dict[str, _UrdfJoint]
    continuous: frozenset[str]
    meshes: tuple[str, ...]


def resolve_mesh_path(filename: str, urdf_dir: Path | None, package_dirs: Sequence[Path]) -> Path | None:
    """Resolve a URDF mesh ``filename`` (``package://``, ``file://`` or relative) to an existing file.

    ``package://pkg/rest`` is looked up as ``d/pkg/rest`` and ``d/rest`` for every
    ``d`` in ``package_dirs`` (and the URDF's folder and its parents), which is
    how ROS packages and example-robot-data lay out their files. Returns ``None``
    when no such file exists.
    """
    candidates: list[Path] = []
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        pkg, _, tail = rest.partition("/")
        roots = list(package_dirs)
        if urdf_dir is not None:
            roots += [urdf_dir, *urdf_dir.parents]
        for root in roots:
            candidates += [Path(root) / rest, Path(root) / tail]
    elif filename.startswith("file://"):
        candidates.append(Path(filename[len("file://"):]))
    else:
        p = Path(filename)
        candidates.append(p if p.is_absolute() or urdf_dir is None else urdf_dir / p)
    for c in candidates:
        if c.is_file():
            return c
    return None


def parse_urdf(path: Path) -> _ParsedUrdf:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise UrdfError(path, "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UrdfError(path, f"cannot read file: {exc}") from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise UrdfError(path, f"malformed XML: {exc}") from None
    if root.tag != "robot":
        raise UrdfError(path, f"root element is <{root.tag}>, expected <robot>")
    joints: dict[str, _UrdfJoint] = {}
    continuous = set()
    for j in root.iter("joint"):
        if j.find("parent") is None:  # transmission/<joint name=...> references, not kinematic joints
            continue
        name, jtype = j.get("name"), j.get("type")
        if jtype in _FLOATING:
            raise UrdfError(
                path,
                f"joint '{name}' is of type '{jtype}': nsmo models fixed-base manipulators only "
                "(remove the floating/planar joint or fix the base to the world)",
            )
        dyn = j.find("dynamics")
        damping = float(dyn.get("damping", 0.0)) if dyn is not None else 0.0
        friction = float(dyn.get("friction", 0.0)) if dyn is not None else 0.0
        joints[name] = _UrdfJoint(name, jtype, damping, friction)
        if jtype == "continuous":
            # Pinocchio represents continuous joints by (cos, sin); nsmo wants one angle per
            # joint, so the joint becomes revolute with unbounded limits (angle not wrapped).
            continuous.add(name)
            j.set("type", "revolute")
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
            lim.set("lower", "-1e10")
            lim.set("upper", "1e10")
    if not any(j.type in _MOVABLE for j in joints.values()):
        raise UrdfError(path, "has no movable joint (revolute, continuous or prismatic)")
    meshes = tuple(m.get("filename", "") for m in root.iter("mesh"))
    return _ParsedUrdf(
        xml=ET.tostring(root, encoding="unicode"),
        robot_name=root.get("name", path.stem),
        joints=joints,
        continuous=frozenset(continuous),
        meshes=meshes,
    )
