"""Where numba caches nsmo's compiled kernels: the user's cache folder, not beside the installed sources.

Files numba writes into ``site-packages/nsmo/__pycache__`` are unknown to pip, survive an uninstall and would leave
a stray namespace package "nsmo" behind. ``import nsmo`` sets it (before numba is imported, which reads it once);
a ``NUMBA_CACHE_DIR`` the user set wins. Standard library only: ``import nsmo`` stays light.

The folder is one per version of the kernels' sources (a hash of every ``_kernels.py`` and ``_numba.py``): numba
checks only the file of the function it loads, and the kernels call (and inline) each other across modules, so a
changed callee in another file would otherwise leave its callers' compiled code stale.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def kernels_tag() -> str:
    """A short hash of the compiled kernels' sources (every ``_kernels.py`` of the package and ``_numba.py``)."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha1()
    for path in sorted(root.rglob("_kernels.py")) + [root / "_numba.py"]:
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def set_numba_cache_dir() -> None:
    if "NUMBA_CACHE_DIR" not in os.environ:
        base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "nsmo" / "numba"
        os.environ["NUMBA_CACHE_DIR"] = str(base / kernels_tag())
