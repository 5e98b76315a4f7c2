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


def as_matrix(x, shape: tuple[int, int], name: str) -> np.ndarray:
    """Return ``x`` as a finite float matrix of the given shape, or raise :class:`InputError`."""
    try:
        arr = np.array(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(name, f"expected a numeric matrix of shape {shape}") from exc
    if arr.shape != tuple(shape):
        raise InputError(name, f"expected shape {tuple(shape)}, got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError(name, "contains NaN or inf")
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


def fast_vector(x, n: int, name: str) -> np.ndarray:
    """Like :func:`as_vector` but without copying a float64 vector and without the finiteness check.

    For the hot path: the caller checks finiteness in a compiled kernel and calls
    :func:`as_vector` for the error message when it fails.
    """
    if type(x) is np.ndarray and x.dtype == np.float64 and x.shape == (n,):
        return x
    return as_vector(x, n, name)


def scalar_or_vector(x, n: int, name: str) -> np.ndarray:
    """A number broadcast to n entries, or a vector of n entries (a new float array); else :class:`InputError`."""
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise InputError(name, f"expected a scalar or {n} values, got shape {arr.shape}")
    return arr.copy()
