"""Catalog of robots that :func:`load_robot` knows by name.

Two sources: the URDFs bundled with nsmo (``urdf/`` in the source tree,
``nsmo/urdf`` in an installed wheel) and the manipulators of the
``example-robot-data`` distribution. From version 4.4 on, example-robot-data
ships no Python loader, only files under its installed ``share`` folder; they are
found through :mod:`importlib.metadata`, never a fixed path.
"""

from __future__ import annotations

import importlib.metadata
import os
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import UnknownNameError, UrdfError
from .robot import Robot

__all__ = ["RobotEntry", "available_robots", "bundled_urdf_dir", "load_robot", "example_robot_data_dir"]


@dataclass(frozen=True)
class RobotEntry:
    """One robot of the catalog.

    Attributes:
        name: The name :func:`load_robot` accepts.
        source: ``"nsmo"`` (bundled) or ``"example-robot-data"``.
        relpath: URDF path inside its source's robot folder.
        description: One line for ``nsmo robots``.
        options: Default keyword arguments of :meth:`Robot.from_urdf` (e.g. locked gripper fingers).
    """

    name: str
    source: str
    relpath: str
    description: str
    options: dict[str, Any] = field(default_factory=dict)


_PANDA_ARM = [f"panda_joint{i}" for i in range(1, 8)]
_UR = dict(end_effector="tool0")

CATALOG: dict[str, RobotEntry] = {
    e.name: e
    for e in [
        RobotEntry("paper_2dof", "nsmo", "paper_2dof.urdf", "the paper's 2-DoF horizontal arm (Section IV), G = 0"),
        RobotEntry("ur3", "example-robot-data", "ur_description/urdf/ur3_robot.urdf", "Universal Robots UR3, 6 joints", _UR),
        RobotEntry("ur5", "example-robot-data", "ur_description/urdf/ur5_robot.urdf", "Universal Robots UR5, 6 joints", _UR),
        RobotEntry("ur10", "example-robot-data", "ur_description/urdf/ur10_robot.urdf", "Universal Robots UR10, 6 joints", _UR),
        RobotEntry(
            "panda", "example-robot-data", "panda_description/urdf/panda.urdf",
            "Franka Emika Panda, 7 arm joints (fingers locked closed)",
            dict(joints=_PANDA_ARM, end_effector="panda_hand_tcp"),
        ),
        RobotEntry(
            "double_pendulum", "example-robot-data", "double_pendulum_description/urdf/double_pendulum.urdf",
            "vertical double pendulum, 2 joints", dict(end_effector="link2"),
        ),
        RobotEntry(
            "kinova", "example-robot-data", "kinova_description/robots/kinova.urdf",
            "Kinova Jaco2 6-DoF (continuous joints 1, 4, 6)", dict(end_effector="j2s6s200_end_effector"),
        ),
        RobotEntry(
            "xarm7", "example-robot-data", "xarm_description/urdf/xarm7.urdf", "UFactory xArm7, 7 joints",
            dict(end_effector="link_eef"),
        ),
        RobotEntry(
            "z1", "example-robot-data", "z1_description/urdf/z1.urdf", "Unitree Z1, 6 arm joints (gripper locked)",
            dict(joints=[f"joint{i}" for i in range(1, 7)], end_effector="link06"),
        ),
    ]
}


def bundled_urdf_dir() -> Path:
    """Folder of the URDFs shipped with nsmo (works from a wheel and from a checkout)."""
    try:
        # nsmo.urdf is a namespace package: files() may give a MultiplexedPath, whose children are paths.
        path = Path(str(resources.files("nsmo.urdf").joinpath("paper_2dof.urdf"))).parent
        if (path / "paper_2dof.urdf").is_file():
            return path
    except ModuleNotFoundError:
        pass
    # Running from a source checkout without installing: the top-level urdf/ folder.
    path = Path(__file__).resolve().parents[2] / "urdf"
    if (path / "paper_2dof.urdf").is_file():
        return path
    raise UrdfError("nsmo.urdf", "bundled URDF folder not found; is nsmo installed correctly?")


@lru_cache(maxsize=1)
def example_robot_data_dir() -> Path:
    """The ``share`` folder of the installed example-robot-data distribution.

    It contains ``example-robot-data/robots/...``, which is also what the
    package's ``package://example-robot-data/...`` mesh URIs resolve against.
    """
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise UrdfError("example-robot-data", "the distribution is not installed (pip install example-robot-data)") from None
    marker = "share/example-robot-data/robots/"
    for f in dist.files or ():
        s = str(f).replace("\\", "/")
        if marker in s:
            return Path(dist.locate_file(s[: s.index(marker) + len("share")]))
    raise UrdfError("example-robot-data", "no URDF found in the installed distribution's files")


def _entry_path(entry: RobotEntry) -> tuple[Path, list[Path]]:
    if entry.source == "nsmo":
        return bundled_urdf_dir() / entry.relpath, []
    share = example_robot_data_dir()
    return share / "example-robot-data" / "robots" / entry.relpath, [share]


def available_robots() -> list[RobotEntry]:
    """Every robot :func:`load_robot` accepts, in catalog order."""
    return list(CATALOG.values())


def robot_urdf_path(name: str) -> Path:
    """The URDF file of a catalog robot."""
    if name not in CATALOG:
        raise UnknownNameError("robot", name, list(CATALOG))
    return _entry_path(CATALOG[name])[0]


def load_robot(name: str | os.PathLike, **kwargs: Any) -> Robot:
    """Load a robot by catalog name (see ``nsmo robots``) or by URDF path (a string or a path object).

    Keyword arguments are those of :meth:`Robot.from_urdf` and override the
    catalog's defaults (e.g. ``load_robot("panda", joints=None)`` keeps the
    fingers actuated).
    """
    if isinstance(name, os.PathLike):
        name = os.fspath(name)
    if not isinstance(name, str):
        raise UnknownNameError("robot", repr(name), list(CATALOG))
    if name not in CATALOG:
        if name.endswith(".urdf") or Path(name).is_file():
            return Robot.from_urdf(name, **kwargs)
        raise UnknownNameError("robot", name, list(CATALOG))
    entry = CATALOG[name]
    path, pkg = _entry_path(entry)
    options = {**entry.options, **kwargs}
    options.setdefault("name", entry.name)
    options["package_dirs"] = [*pkg, *options.get("package_dirs", ())]
    return Robot.from_urdf(path, **options)
