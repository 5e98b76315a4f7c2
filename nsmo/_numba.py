"""numba set-up and the few compiled helpers several concepts share.

Each concept keeps its compiled inner loops beside it (``estimation/_kernels.py``,
``control/_kernels.py``, ``sim/_kernels.py``); what they have in common sits here, below
all of them: where numba caches its compiled code, the switching function σ that both
the observer (eq. 14) and the controller (eq. 30) apply (codes from
:func:`nsmo.switching.switching_code`: 0 sign, 1 sat, 2 tanh), and the finiteness
check of the hot paths.

A numba call costs about 50 ns per argument, so each object keeps its vectors as the
rows of one or two buffers and the kernels take few arguments; each kernel module
documents its buffer layouts.
"""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path

import numpy as np

from ._cache import set_numba_cache_dir

set_numba_cache_dir()         # before numba reads it (nsmo/__init__ has set it already, as a rule)

from numba import njit  # noqa: E402

__all__ = ["all_finite", "entry_point", "kernels_cached", "mark_kernels_cached", "njit", "once", "sigma", "warm_up"]


@njit(cache=True, inline="always")
def sigma(kind, z):
    """The switching function: 0 sgn(z), 1 sat(z), 2 tanh(z) (z already divided by the boundary layer)."""
    if kind == 0:
        return 1.0 if z > 0 else (-1.0 if z < 0 else 0.0)
    if kind == 1:
        return min(1.0, max(-1.0, z))
    return math.tanh(z)


@njit(cache=True, inline="always")
def all_finite(a, b):
    """True if every entry of the vectors a and b is finite."""
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    for i in range(b.shape[0]):
        if not math.isfinite(b[i]):
            return False
    return True


def once(fn):
    """Decorator for a kernel module's ``warm_up``: the body runs on the first call only."""
    done = False

    @functools.wraps(fn)
    def wrapper() -> None:
        nonlocal done
        if not done:
            done = True
            fn()

    return wrapper


@once
def warm_up() -> None:
    """Compile the shared helpers (or load them from numba's cache) for the argument kinds the loops pass."""
    z = np.zeros(1)
    ro = np.zeros(1)
    ro.flags.writeable = False
    for v in (z, ro):
        all_finite(v, v)
    sigma(1, 0.0)


def entry_point(kernel, *example):
    """The compiled function of ``kernel`` for exactly the types of ``example`` (compiled, or loaded from the
    cache, now), called without the dispatcher: the dispatcher's type resolution costs about 40 ns per argument,
    the call itself then about half.

    Only for arguments whose types never change: the caller's own buffers and what Pinocchio returns. The compiled
    function does not check what it is given (a float32 or a strided array would be read as the example's type),
    so arguments a user passes must go through the dispatcher.
    """
    from numba import typeof

    sig = tuple(typeof(a) for a in example)
    try:
        if sig not in kernel.overloads:
            kernel.compile(sig)
        return kernel.overloads[sig].entry_point
    except (AttributeError, KeyError, TypeError):   # another numba's internals: the dispatcher, slower but the same
        return kernel


def _marker() -> Path:
    """A file that says this installation's kernels are in the cache (one per nsmo version and install folder)."""
    import hashlib

    from . import __version__

    here = str(Path(__file__).resolve().parent)
    tag = hashlib.sha1(here.encode()).hexdigest()[:12]
    return Path(os.environ["NUMBA_CACHE_DIR"]) / f".compiled-{__version__}-{tag}"


def kernels_cached() -> bool:
    """Whether a run of this installation has compiled its kernels into the cache (so a run starts at once)."""
    return _marker().is_file()


def mark_kernels_cached() -> None:
    """Record that the kernels are compiled (after a run that used them); quietly nothing if the cache is read-only."""
    try:
        _marker().parent.mkdir(parents=True, exist_ok=True)
        _marker().touch()
    except OSError:
        pass
