"""Joint logs as NPZ: nsmo's own log format, and the ``log.npz`` that ``nsmo run`` writes.

A joint-log NPZ (what :func:`write_npz` writes) holds ``t``, ``q``, ``joint_names`` and any of
``tau``, ``current``, ``v``, ``tau_cmd``. A run's ``log.npz`` holds both runs under
``protected/`` and ``unprotected/``; read as a log it gives what a real arm would have
recorded: the encoder reading ``y`` as q, the applied torque ``u`` as tau, and the plant's
velocity as v.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from .._files import atomic_write
from ..errors import LogError
from .log import SIGNALS, JointLog

__all__ = ["RUNS", "read_npz", "write_npz"]

#: The runs of a ``nsmo run`` log.
RUNS = ("protected", "unprotected")


def read_npz(path: str | Path, *, run: str = "protected") -> JointLog:
    """Read a joint log from an NPZ file (nsmo's joint-log format, or a run's ``log.npz``).

    Args:
        path: The file.
        run: For a run's ``log.npz``: ``"protected"`` or ``"unprotected"``.
    """
    path = Path(path)
    if not path.is_file():
        raise LogError(path, "file not found")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise LogError(path, f"not a NumPy .npz file ({exc})") from None
    if "joint_names" not in data:
        raise LogError(path, f"no 'joint_names' array; keys: {sorted(data)}")
    names = tuple(str(s) for s in data["joint_names"])
    if f"{RUNS[0]}/t" in data:
        if run not in RUNS:
            raise LogError(path, f"run {run!r}: expected one of {RUNS}")
        p = f"{run}/"
        return JointLog(data[p + "t"], data[p + "y"], names, tau=data[p + "u"], v=data[p + "v"],
                        source=f"{path} ({run} run)", notes=[f"the {run} run of an nsmo run log: q = encoder reading, "
                                                             "tau = applied torque"])
    if "t" not in data or "q" not in data:
        raise LogError(path, f"neither a joint log (keys t, q, tau, joint_names) nor an nsmo run log; keys: {sorted(data)}")
    sig = {k: data[k] for k in SIGNALS if k in data}
    return JointLog(data["t"], joint_names=names, source=str(path), **sig)


def write_npz(log: JointLog, path: str | Path) -> Path:
    """Write ``log`` as a joint-log NPZ (compressed)."""
    path = Path(path)
    return atomic_write(path, lambda tmp: np.savez_compressed(tmp, t=log.t, joint_names=np.array(log.joint_names),
                                                              **log.signals()), suffix=".npz")
