"""Output folders written whole or not at all, each marked as nsmo's and able to say what made it.

A folder is written into a temporary folder beside the target and moved in only when complete.
It holds ``nsmo-output.json``: the command, the time, and the versions of nsmo, Python,
Pinocchio, NumPy, numba, SciPy and cvxpy. An existing target is replaced whole when it is an
earlier nsmo output (it has that file), and refused when it holds anything else, so that a
stale file of an earlier run never survives next to new ones, and nobody's folder is merged into;
a folder that holds one of the command's inputs is refused too. An interrupt between the swap's
two moves puts the previous output back. Output files (thresholds, trajectories) replace only
what the same command wrote before, unless ``--force``.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import os
import platform
import shutil
import sys
import tempfile
from pathlib import Path

from ..errors import NsmoError

__all__ = ["MARKER", "atomic_folder", "check_out_dir", "check_out_file", "check_writable", "first_line_has", "versions"]

MARKER = "nsmo-output.json"
#: The command line recorded in an output's marker (the ``nsmo`` command sets it; else ``sys.argv``).
COMMAND: list | None = None


def versions() -> dict:
    """The versions of what produced an output (nsmo, Python, and the numerical libraries)."""
    import importlib.metadata

    out = {"python": platform.python_version(), "machine": platform.machine(), "system": platform.platform()}
    for dist in ("nsmo", "pin", "numpy", "numba", "scipy", "cvxpy"):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    return out


def _holds(folder: Path, inputs) -> str | None:
    """The first of ``inputs`` (paths; names that are not files are skipped) that lies in ``folder``, or None."""
    root = folder.resolve()
    for p in inputs:
        if p is None or not Path(p).exists():
            continue
        q = Path(p).resolve()
        if q == root or root in q.parents:
            return str(p)
    return None


def check_out_dir(out: str | Path, option: str = "--out", inputs=()) -> Path:
    """Refuse, before any work is done, an output path nsmo must not or cannot write.

    Refused: a path that exists and is not a folder; a folder that holds one of ``inputs`` (the command's input
    files: an output folder is replaced whole); a non-empty folder that is not an earlier nsmo output; a place
    where no folder can be created (checked by creating and removing one).
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NsmoError(f"{option} {out}: exists and is not a folder")
    held = _holds(out, inputs) if out.is_dir() else None
    if held is not None:
        raise NsmoError(f"{option} {out}: holds the input {held}, and an output folder is replaced whole; give "
                        "another folder")
    if out.is_dir():
        entries = sorted(p.name for p in out.iterdir())
        if entries and MARKER not in entries:
            shown = ", ".join(entries[:5]) + (" ..." if len(entries) > 5 else "")
            raise NsmoError(f"{option} {out}: a folder with other files ({shown}) that is not an earlier nsmo "
                            "output; give a new or an empty folder")
    check_writable(out.parent, f"{option} {out}")
    return out


def check_out_file(out: str | Path, *, suffix: str | None = None, force: bool = True, option: str = "--out",
                   ours=None, inputs=()) -> Path:
    """Refuse, before any work is done, an output file nsmo must not or cannot write: a folder, a name without the
    ``suffix`` the format needs, one of ``inputs``, an existing file without ``force`` unless ``ours(path)`` says
    nsmo wrote it (the same command's earlier output), a place where nothing can be written."""
    out = Path(out)
    if out.is_dir():
        raise NsmoError(f"{option} {out}: is a folder" + (f"; expected a {suffix} file name" if suffix else ""))
    if suffix is not None and out.suffix != suffix:
        raise NsmoError(f"{option} {out}: expected a {suffix} file name")
    if out.exists() and any(p is not None and Path(p).exists() and Path(p).resolve() == out.resolve() for p in inputs):
        raise NsmoError(f"{option} {out}: is an input of this command")
    if out.exists() and not force and not (ours is not None and ours(out)):
        why = "was not written by this command" if ours is not None else "exists"
        raise NsmoError(f"{option} {out}: {why} (give --force to replace it)")
    check_writable(out.parent if str(out.parent) else Path("."), f"{option} {out}")
    return out


def first_line_has(path: Path, text: str) -> bool:
    """Whether the first line of the text file ``path`` contains ``text`` (how nsmo recognises its own files)."""
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as fh:
            return text in fh.readline()
    except OSError:
        return False


def check_writable(folder: Path, what: str) -> None:
    """Refuse a folder where nothing can be written (created if missing; probed with a temporary folder)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        Path(tempfile.mkdtemp(prefix=".nsmo-probe-", dir=folder)).rmdir()
    except OSError as exc:
        raise NsmoError(f"{what}: cannot write there ({exc.strerror or exc})") from None


@contextlib.contextmanager
def atomic_folder(out: str | Path, option: str = "--out"):
    """Yield a temporary folder beside ``out``; on success it becomes ``out`` (an earlier nsmo output there is
    replaced whole). An exception, Ctrl-C, SIGTERM or SIGHUP (see :func:`nsmo.cli.main`) leaves ``out`` as it
    was and removes the temporary folder."""
    out = check_out_dir(out, option)
    tmp = Path(tempfile.mkdtemp(prefix=".nsmo-", dir=out.parent))
    old = None
    try:
        yield tmp
        (tmp / MARKER).write_text(json.dumps({
            "command": COMMAND if COMMAND is not None else [Path(sys.argv[0]).name, *sys.argv[1:]],
            "written": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "versions": versions()}, indent=2))
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=".nsmo-old-", dir=out.parent))
            os.replace(out, old / "previous")
        os.replace(tmp, out)
    finally:
        if old is not None and not out.exists() and (old / "previous").exists():
            os.replace(old / "previous", out)     # interrupted between the two moves: the previous output back
        shutil.rmtree(tmp, ignore_errors=True)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
