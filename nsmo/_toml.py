"""Reading TOML files whose every key is checked: typed access with errors naming file and key.

Used by scenario files (:mod:`nsmo.sim.scenario`) and protection tables
(:meth:`nsmo.ProtectionParams.from_toml`).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ConfigError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["Reader", "load_toml"]


def load_toml(path: Path) -> dict:
    """Parse a TOML file; a syntax error raises :class:`ConfigError` naming the file."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "<file>", Path(path).name, f"valid UTF-8 TOML ({exc})") from None


class Reader:
    """Typed access to one table of a scenario file, with errors that name file and key."""

    def __init__(self, src: Any, table: dict, prefix: str, allowed: set[str]):
        self.src, self.t, self.prefix = src, table, prefix
        if not isinstance(table, dict):
            raise ConfigError(src, prefix.rstrip("."), table, "a table")
        for key in table:
            if key not in allowed:
                raise ConfigError(src, prefix + key, table[key], "one of the keys " + ", ".join(sorted(allowed)))

    def key(self, k: str) -> str:
        return self.prefix + k

    def has(self, k: str) -> bool:
        return k in self.t

    def number(self, k, default=None, *, positive=False, nonneg=False, integer=False):
        if k not in self.t:
            if default is None:
                raise ConfigError(self.src, self.key(k), None, "a value (missing key)")
            return default
        v = self.t[k]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
        if integer:
            ok = ok and float(v).is_integer()
        if not ok or (positive and v <= 0) or (nonneg and v < 0):
            what = "an integer" if integer else "a number"
            what = f"a positive {what[2:]}" if positive else f"a non-negative {what[2:]}" if nonneg else what
            raise ConfigError(self.src, self.key(k), v, what)
        return int(v) if integer else float(v)

    def string(self, k, default=None, choices=None):
        if k not in self.t:
            if default is None:
                raise ConfigError(self.src, self.key(k), None, "a string (missing key)")
            return default
        v = self.t[k]
        if not isinstance(v, str) or (choices is not None and v not in choices):
            raise ConfigError(self.src, self.key(k), v, "one of " + ", ".join(repr(c) for c in choices) if choices else "a string")
        return v

    def vector(self, k, n=None, default=None, *, nonneg=False, length=None):
        """A number (broadcast to n) or a list of numbers."""
        if k not in self.t:
            return default
        v = self.t[k]
        expect = f"a number or a list of {n or length} numbers" + (" (non-negative)" if nonneg else "")
        if isinstance(v, bool):
            raise ConfigError(self.src, self.key(k), v, expect)
        if isinstance(v, (int, float)):
            if length is not None:
                raise ConfigError(self.src, self.key(k), v, f"a list of {length} numbers")
            arr = np.full(n, float(v))
        elif isinstance(v, list) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            arr = np.array(v, dtype=float)
            want = length if length is not None else n
            if want is not None and arr.shape != (want,):
                raise ConfigError(self.src, self.key(k), v, expect)
        else:
            raise ConfigError(self.src, self.key(k), v, expect)
        if not np.isfinite(arr).all() or (nonneg and np.any(arr < 0)):
            raise ConfigError(self.src, self.key(k), v, expect)
        return arr
