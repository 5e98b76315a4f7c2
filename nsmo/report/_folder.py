"""Output folders written whole or not at all."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

from ..errors import NsmoError

__all__ = ["atomic_folder", "check_out_dir"]


def check_out_dir(out: str | Path, option: str = "--out") -> Path:
    """Refuse an output path that exists and is not a folder (before any work is done)."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise NsmoError(f"{option} {out}: exists and is not a folder")
    return out


@contextlib.contextmanager
def atomic_folder(out: str | Path, option: str = "--out"):
    """Yield a temporary folder beside ``out``; on success its files are moved into ``out``.

    An exception (or an interruption) leaves ``out`` as it was and removes the temporary
    folder, so no half-written file is ever left in ``out``.
    """
    out = check_out_dir(out, option)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".nsmo-", dir=out.parent))
    try:
        yield tmp
        out.mkdir(exist_ok=True)
        for f in tmp.iterdir():
            os.replace(f, out / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
