"""Input validation shared by every public entry point (shape and finiteness)."""

from __future__ import annotations

import numpy as np

from .errors import InputError


def as_vector(x, n: int, name: str) -> np.ndarray:
    """Return ``x`` as a float vector of length ``n``, or raise :class:`InputError`.

    Rejects wrong shapes, non-numeric content, NaN and inf. Always returns a
    new array, so callers may keep it without aliasing the caller's buffer.
    """
    if np.iscomplexobj(x):
        raise InputError(name, f"expected a real vector of length {n}, got complex values {x!r}")
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f"expected a numeric vector of length {n}, got {x!r}") from exc
    if arr.ndim == 0 and n == 1:
        arr = arr.reshape(1)
    if arr.shape != (n,):
        raise InputError(name, f"expected shape ({n},), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        bad = [i for i in range(n) if not np.isfinite(arr[i])]
        raise InputError(name, f"contains NaN or inf at index {bad}: {arr.tolist()}")
    return arr


def positive_scalar(x, name: str, *, allow_zero: bool = False) -> float:
    """Return ``x`` as a finite positive float, or raise :class:`InputError`."""
    try:
        val = float(x)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f"expected a number, got {x!r}") from exc
    if not np.isfinite(val) or val < 0 or (val == 0 and not allow_zero):
        raise InputError(name, f"expected a finite {'non-negative' if allow_zero else 'positive'} number, got {x!r}")
    return val


_F64 = np.dtype(np.float64)


def fast_vector(x, n: int, name: str) -> np.ndarray:
    """Like :func:`as_vector` but without copying a float64 vector and without the finiteness check.

    For the hot path: the caller checks finiteness in a compiled kernel and calls
    :func:`as_vector` for the error message when it fails.
    """
    if type(x) is np.ndarray and x.dtype is _F64 and x.shape == (n,):
        return x
    return as_vector(x, n, name)


def per_joint(value, n: int) -> np.ndarray | None:
    """One number for every joint, or n numbers, as a new float vector (non-finite entries kept, for the caller to
    judge); ``None`` if it is neither: not numbers (booleans and strings are not), or another count. The one parser
    of per-joint values that the observers, the cycle, the plant's friction and the ``[protection]`` table share."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError):
        return None
    if raw.dtype.kind not in "iuf" or raw.ndim > 1:
        return None
    arr = raw.astype(float)
    return np.full(n, float(arr)) if arr.ndim == 0 else arr.copy() if arr.shape == (n,) else None


def scalar_or_vector(x, n: int, name: str) -> np.ndarray:
    """A number broadcast to n entries, or a vector of n entries (a new float array); else :class:`InputError`."""
    arr = per_joint(x, n)
    if arr is None:
        raise InputError(name, f"expected a number or {n} numbers, got {x!r}")
    return arr
