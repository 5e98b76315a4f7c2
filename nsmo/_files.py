"""Files written whole or not at all: into a temporary file beside the target, then moved over it.

Every file nsmo writes goes through :func:`atomic_write`, so an interrupted command never leaves a
half-written log, table or page where a complete one was.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

__all__ = ["atomic_write", "atomic_write_text"]


def atomic_write(path: str | Path, write: Callable[[Path], object], *, suffix: str = "") -> Path:
    """Call ``write(tmp)`` on a temporary path beside ``path`` (named ``<name>.tmp<suffix>``, e.g. ``.npz`` for
    NumPy's savers, which add it), then move it over ``path``; on any exception the temporary file is removed
    and ``path`` is left as it was."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp" + suffix)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` whole or not at all (:func:`atomic_write`)."""
    return atomic_write(path, lambda tmp: tmp.write_text(text))
