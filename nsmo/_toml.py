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

__all__ = ["Reader", "dumps", "load_toml", "plain"]


def load_toml(path: Path) -> dict:
    """Parse a TOML file; a missing file, a folder, an unreadable file or a syntax error raises :class:`ConfigError`
    naming the file."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "<file>", Path(path).name, f"valid UTF-8 TOML ({exc})") from None
    except IsADirectoryError:
        raise ConfigError(str(path), "<file>", str(path), "a TOML file (this is a folder)") from None
    except OSError as exc:
        raise ConfigError(str(path), "<file>", str(path), f"a readable TOML file ({exc.strerror or exc})") from None


def plain(value: Any) -> Any:
    """A value as TOML can hold it: arrays to (nested) lists, NumPy scalars to Python numbers, tuples to lists."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, list)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items() if v is not None}
    if isinstance(value, Path):
        return str(value)
    return value


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not np.isfinite(v):
            return "inf" if v > 0 else "-inf" if v < 0 else "nan"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else _value(k)


def dumps(doc: dict, header: str = "") -> str:
    """TOML text of a document of plain values (:func:`plain`): top-level keys, then tables, then arrays of
    tables (the subset nsmo's scenario files use; :func:`load_toml` reads it back to the same values)."""
    doc = plain(doc)
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]
    scalars = {k: v for k, v in doc.items() if not isinstance(v, dict) and not (
        isinstance(v, list) and v and all(isinstance(x, dict) for x in v))}
    lines += [f"{_key(k)} = {_value(v)}" for k, v in scalars.items()]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += ["", f"[{_key(k)}]"] + [f"{_key(a)} = {_value(b)}" for a, b in v.items()]
    for k, v in doc.items():
        if k not in scalars and isinstance(v, list):
            for item in v:
                lines += ["", f"[[{_key(k)}]]"] + [f"{_key(a)} = {_value(b)}" for a, b in item.items()]
    return "\n".join(lines) + "\n"


class Reader:
    """Typed access to one table of a scenario file, with errors that name file and key.

    :attr:`used` records every key read with the value it resolved to (the default where the key is absent):
    the table with every default made explicit.
    """

    def __init__(self, src: Any, table: dict, prefix: str, allowed: set[str]):
        self.src, self.t, self.prefix = src, table, prefix
        self.used: dict[str, Any] = {}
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
            self.used[k] = default
            return default
        v = self.t[k]
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
        if integer:
            ok = ok and float(v).is_integer()
        if not ok or (positive and v <= 0) or (nonneg and v < 0):
            what = "an integer" if integer else "a number"
            what = f"a positive {what[2:]}" if positive else f"a non-negative {what[2:]}" if nonneg else what
            raise ConfigError(self.src, self.key(k), v, what)
        self.used[k] = int(v) if integer else float(v)
        return self.used[k]

    def boolean(self, k, default: bool) -> bool:
        v = self.t.get(k, default)
        if not isinstance(v, bool):
            raise ConfigError(self.src, self.key(k), v, "true or false")
        self.used[k] = v
        return v

    def string(self, k, default=None, choices=None):
        if k not in self.t:
            if default is None:
                raise ConfigError(self.src, self.key(k), None, "a string (missing key)")
            self.used[k] = default
            return default
        v = self.t[k]
        if not isinstance(v, str) or (choices is not None and v not in choices):
            raise ConfigError(self.src, self.key(k), v, "one of " + ", ".join(repr(c) for c in choices) if choices else "a string")
        self.used[k] = v
        return v

    def vector(self, k, n=None, default=None, *, nonneg=False, length=None):
        """A number (broadcast to n) or a list of numbers."""
        if k not in self.t:
            if default is not None:
                self.used[k] = np.array(default, dtype=float)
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
        self.used[k] = arr
        return arr
