"""Reading a URDF for Pinocchio: validation, joint types, ``<dynamics>``, meshes, normalization.

Continuous joints become revolute joints with unbounded limits, so that every joint has
one coordinate (an angle, not a cos/sin pair); floating and planar joints are refused.

Everything that would load silently wrong is refused with the link or joint and the value:
duplicate link or joint names, a joint whose parent or child link is missing, a link with two
parents (a kinematic loop), a revolute or prismatic joint without ``<limit>``, ``lower > upper``,
numbers that are not numbers (``"abc"``, ``"nan"``), negative masses, damping or friction, and
inertia tensors that no rigid body has (not positive semidefinite, or principal moments that
break the triangle inequality I₁ + I₂ ≥ I₃). ``<mimic>`` joints are recorded: a robot that keeps
one actuated is refused (:class:`nsmo.Robot` models independent joints).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, Sequence

import numpy as np

from ..errors import UrdfError

__all__ = ["LockedJoints", "ParsedUrdf", "UrdfJoint", "parse_urdf", "resolve_mesh_path", "visual_geometry"]

_MOVABLE = ("revolute", "continuous", "prismatic")
_FLOATING = ("floating", "planar")


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    damping: float
    friction: float


@dataclass(frozen=True)
class ParsedUrdf:
    """A URDF read and normalized for Pinocchio (continuous joints made revolute)."""

    xml: str
    robot_name: str
    joints: dict[str, UrdfJoint]
    continuous: frozenset[str]
    meshes: tuple[str, ...]
    mimic: dict = None        # joint name -> the joint it mimics


class LockedJoints(NamedTuple):
    """The joints locked out of the full URDF model: their Pinocchio ids in it, and the full configuration they are
    locked at (what ``pin.buildReducedModel`` took)."""

    ids: tuple
    q_ref: np.ndarray


def visual_geometry(parsed: ParsedUrdf, urdf_dir: Path | None, package_dirs: Sequence[Path],
                    locked: LockedJoints | None, name: str, tag: str = "visual"):
    """The Pinocchio model and visual (or, with ``tag = "collision"``, collision) ``GeometryModel`` of a parsed URDF,
    reduced as the dynamics were (``locked``).

    Mesh references that resolve are made absolute; those that do not are left out, with one warning saying how
    many (the dynamics never needed them).
    """
    import pinocchio as pin

    root = ET.fromstring(parsed.xml)
    dropped = 0
    for link in root.iter("link"):
        for vis in list(link.findall(tag)):
            mesh = vis.find("geometry/mesh")
            if mesh is None:
                continue
            path = resolve_mesh_path(mesh.get("filename", ""), urdf_dir, package_dirs)
            if path is None:
                link.remove(vis)
                dropped += 1
            else:
                mesh.set("filename", str(path))
    if dropped:
        warnings.warn(f"{name}: {dropped} {tag} mesh(es) not found, left out", stacklevel=3)
    xml = ET.tostring(root, encoding="unicode")
    full = pin.buildModelFromXML(xml)
    pkg = [str(p) for p in package_dirs] + ([str(urdf_dir)] if urdf_dir else [])
    kind = pin.GeometryType.VISUAL if tag == "visual" else pin.GeometryType.COLLISION
    geom = pin.buildGeomFromUrdfString(full, xml, kind, package_dirs=pkg)
    if locked is None:
        return full, geom
    return pin.buildReducedModel(full, geom, list(locked.ids), locked.q_ref)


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


def _number(path, where: str, attr: str, text, *, nonneg: bool = False) -> float:
    """A finite number from an attribute, or :class:`UrdfError` naming the element and attribute."""
    try:
        val = float(text)
    except (TypeError, ValueError):
        raise UrdfError(path, f"{where}: {attr}={text!r} is not a number") from None
    if not np.isfinite(val):
        raise UrdfError(path, f"{where}: {attr}={text!r} is not a finite number")
    if nonneg and val < 0:
        raise UrdfError(path, f"{where}: {attr}={text!r} is negative (expected >= 0)")
    return val


def _check_inertial(path, link) -> None:
    """Mass ≥ 0 and an inertia tensor a rigid body can have (PSD, triangle inequality on the principal moments)."""
    inertial = link.find("inertial")
    if inertial is None:
        return
    name = link.get("name")
    mass = inertial.find("mass")
    if mass is not None:
        _number(path, f"link '{name}' <mass>", "value", mass.get("value"), nonneg=True)
    el = inertial.find("inertia")
    if el is None:
        return
    v = {k: _number(path, f"link '{name}' <inertia>", k, el.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    I = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]])
    eig = np.linalg.eigvalsh(I)
    tol = 1e-9 * max(float(np.abs(eig).max()), 1e-12)
    if eig[0] < -tol:
        raise UrdfError(path, f"link '{name}': the inertia tensor is not positive semidefinite "
                              f"(principal moments {np.round(eig, 9).tolist()})")
    if eig[0] + eig[1] < eig[2] - tol:
        raise UrdfError(path, f"link '{name}': the principal moments {np.round(eig, 9).tolist()} break the triangle "
                              "inequality I1 + I2 >= I3: no rigid body has this inertia")


def _read_root(path: Path):
    """The file's ``<robot>`` element."""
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
    return root


def _check_tree(path: Path, root) -> list:
    """Links and joints named once each, every joint between two links of the file, no link the child of two
    joints; returns the kinematic joints (those with a parent)."""
    links = [link.get("name") for link in root.findall("link")]
    dup = sorted({x for x in links if links.count(x) > 1})
    if dup:
        raise UrdfError(path, f"link name(s) {dup} appear more than once")
    for link in root.findall("link"):
        _check_inertial(path, link)
    kinematic = [j for j in root.findall("joint") if j.find("parent") is not None]
    names = [j.get("name") for j in kinematic]
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        raise UrdfError(path, f"joint name(s) {dup} appear more than once")
    parent_of: dict[str, str] = {}
    for j in kinematic:
        name = j.get("name")
        for tag in ("parent", "child"):
            el = j.find(tag)
            link = None if el is None else el.get("link")
            if link not in links:
                raise UrdfError(path, f"joint '{name}': its {tag} link {link!r} is not a <link> of the file")
        child = j.find("child").get("link")
        if child in parent_of:
            raise UrdfError(path, f"link '{child}' is the child of two joints ('{parent_of[child]}' and '{name}'): "
                                  "a kinematic loop, which a URDF tree cannot hold")
        parent_of[child] = name
    return kinematic


def _read_joint(path: Path, j) -> UrdfJoint:
    """One joint's type, limits (checked) and ``<dynamics>``; a continuous joint is rewritten in place as a revolute
    one with unbounded limits (Pinocchio represents it by (cos, sin); nsmo wants one angle, not wrapped)."""
    name, jtype = j.get("name"), j.get("type")
    lim = j.find("limit")
    if jtype in ("revolute", "prismatic"):
        if lim is None:
            raise UrdfError(path, f"joint '{name}' ({jtype}) has no <limit lower upper effort velocity>")
        lo = _number(path, f"joint '{name}' <limit>", "lower", lim.get("lower", "0"))
        hi = _number(path, f"joint '{name}' <limit>", "upper", lim.get("upper", "0"))
        if lo > hi:
            raise UrdfError(path, f"joint '{name}' <limit>: lower={lo:g} > upper={hi:g}")
    if lim is not None:
        for attr in ("effort", "velocity"):
            if lim.get(attr) is not None:
                _number(path, f"joint '{name}' <limit>", attr, lim.get(attr), nonneg=True)
    if jtype in _FLOATING:
        raise UrdfError(path, f"joint '{name}' is of type '{jtype}': nsmo models fixed-base manipulators only "
                              "(remove the floating/planar joint or fix the base to the world)")
    dyn = j.find("dynamics")
    damping = _number(path, f"joint '{name}' <dynamics>", "damping", dyn.get("damping", 0.0), nonneg=True) \
        if dyn is not None else 0.0
    friction = _number(path, f"joint '{name}' <dynamics>", "friction", dyn.get("friction", 0.0), nonneg=True) \
        if dyn is not None else 0.0
    if jtype == "continuous":
        j.set("type", "revolute")
        if lim is None:
            lim = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
        lim.set("lower", "-1e10")
        lim.set("upper", "1e10")
    return UrdfJoint(name, jtype, damping, friction)


def parse_urdf(path: Path) -> ParsedUrdf:
    """Read and check a URDF once (XML, tree, inertias, limits, joint types), for Pinocchio and for drawing."""
    root = _read_root(path)
    kinematic = _check_tree(path, root)
    mimic = {j.get("name"): j.find("mimic").get("joint") for j in kinematic if j.find("mimic") is not None}
    joints = {j.get("name"): _read_joint(path, j) for j in kinematic}
    if not any(j.type in _MOVABLE for j in joints.values()):
        raise UrdfError(path, "has no movable joint (revolute, continuous or prismatic)")
    return ParsedUrdf(
        xml=ET.tostring(root, encoding="unicode"),
        robot_name=root.get("name", path.stem),
        joints=joints,
        continuous=frozenset(nm for nm, j in joints.items() if j.type == "continuous"),
        meshes=tuple(m.get("filename", "") for m in root.iter("mesh")),
        mimic=mimic,
    )
