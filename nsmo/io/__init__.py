"""Recorded data in: joint logs from CSV, NPZ and ROS bags, at any sample rate.

* :mod:`~nsmo.io.log` — :class:`JointLog`: time, positions, torques or currents; fitting it to
  a robot (joints by name, currents → torques) and to a uniform time grid;
* :mod:`~nsmo.io.csv`, :mod:`~nsmo.io.npz`, :mod:`~nsmo.io.bag` — readers and writers.

:func:`read_log` picks the reader from the file; :func:`prepare_log` does the whole way from
a file to logs the observer can run on.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import LogError
from .bag import DEFAULT_TOPIC, read_bag
from .csv import parse_columns, read_csv, write_csv
from .log import MIN_SAMPLES, SIGNALS, JointLog
from .npz import read_npz, write_npz

__all__ = ["DEFAULT_TOPIC", "GAPS", "MIN_SAMPLES", "SIGNALS", "JointLog", "parse_columns", "prepare_log", "read_bag",
           "read_csv", "read_log", "read_npz", "write_csv", "write_log", "write_npz"]

#: What :func:`prepare_log` does with a gap longer than ``max_gap`` periods.
GAPS = ("error", "split")


def _is_bag(path: Path) -> bool:
    return path.suffix in (".bag", ".db3", ".mcap") or (path.is_dir() and (path / "metadata.yaml").is_file())


def read_log(path: str | Path, robot=None, *, columns: Any = None, topic: str = DEFAULT_TOPIC, run: str = "protected",
             time_unit: str | None = None, effort: str = "tau", delimiter: str | None = None) -> JointLog:
    """Read a log as recorded, by its kind: ``.csv``, ``.npz``, or a ROS bag (``.bag``, a ROS 2 folder, ``.db3``, ``.mcap``).

    Args:
        path: The file (or ROS 2 bag folder).
        robot: Needed for bags and column maps (its joint names select and order the columns).
        columns, time_unit, delimiter: For CSV: see :func:`nsmo.io.csv.read_csv`.
        topic, effort: For bags: see :func:`nsmo.io.bag.read_bag`.
        run: For an ``nsmo run`` log.npz: which run.
    """
    path = Path(path)
    if not path.exists():
        raise LogError(path, "file not found")
    names = None if robot is None else robot.joint_names
    if _is_bag(path):
        if names is None:
            raise LogError(path, "reading a bag needs the robot (its joint names)")
        return read_bag(path, names, topic=topic, effort=effort)
    if path.suffix == ".npz":
        return read_npz(path, run=run)
    if path.suffix in (".csv", ".txt"):
        return read_csv(path, columns=columns, joint_names=names, time_unit=time_unit, delimiter=delimiter)
    raise LogError(path, "unknown log format: expected .csv, .npz, a ROS 1 .bag, or a ROS 2 bag (folder, .db3, .mcap)")


def prepare_log(path: str | Path, robot, *, rate: float | None = None, gaps: str = "error", max_gap: float = 5.0,
                drive_gain=None, torque_sign=None, stamps: str = "auto", **read_options: Any) -> list[JointLog]:
    """Read a log and make it ready for the observer: the robot's joints, torques, a uniform grid
    (:meth:`JointLog.resample` with ``rate``, ``max_gap`` and ``stamps``).

    Returns one log, or one per piece between gaps with ``gaps="split"``.
    """
    if gaps not in GAPS:
        raise LogError(path, f"gaps {gaps!r}: expected one of {GAPS}")
    log = read_log(path, robot, **read_options).for_robot(robot, drive_gain=drive_gain, torque_sign=torque_sign)
    pieces = log.split_gaps(max_gap) if gaps == "split" else [log]
    return [p.resample(rate, max_gap=max_gap, stamps=stamps) for p in pieces]


def write_log(log: JointLog, path: str | Path) -> Path:
    """Write a log as CSV or NPZ, by the file's suffix."""
    path = Path(path)
    if path.suffix == ".csv":
        return write_csv(log, path)
    if path.suffix == ".npz":
        return write_npz(log, path)
    raise LogError(path, "expected a .csv or .npz file name")
