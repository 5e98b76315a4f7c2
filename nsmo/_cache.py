"""Where numba caches nsmo's compiled kernels: the user's cache folder, not beside the installed sources.

Files numba writes into ``site-packages/nsmo/__pycache__`` are unknown to pip, survive an uninstall and would leave
a stray namespace package "nsmo" behind. ``import nsmo`` sets it (before numba is imported, which reads it once);
a ``NUMBA_CACHE_DIR`` the user set wins. Standard library only: ``import nsmo`` stays light.
"""

from __future__ import annotations

import os
from pathlib import Path


def set_numba_cache_dir() -> None:
    os.environ.setdefault(
        "NUMBA_CACHE_DIR", str(Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "nsmo" / "numba"))
