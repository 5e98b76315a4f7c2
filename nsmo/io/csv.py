"""Joint logs as CSV: nsmo's own header format, or any table with a column map.

nsmo's format (what :func:`write_csv` writes and :func:`read_csv` reads): a header row

    t, q.<joint>..., tau.<joint>... (or current.<joint>...), [v.<joint>...], [tau_cmd.<joint>...]

with the URDF's joint names, one row per sample, t in seconds. Columns with other names
are ignored (they are listed in the log's notes).

Other tools' tables (a headerless file, or a header nsmo does not know): a column map
names the columns, 0-based, in the robot's joint order, e.g. ``"t,q:1-6,current:13-18"``
(``t`` alone is column 0), or the same as a TOML table ``[columns]`` with ``t = 0``,
``q = [1, 6]``, ``current = [13, 18]`` (inclusive ranges) and optional ``time_unit``.

Cells are separated by commas, semicolons or tabs: the one the first line holds (commas first),
or ``delimiter``. A semicolon table whose numbers have decimal commas (``0,25;1,5``, what a
spreadsheet in a German or French locale exports) is read as such. A byte-order mark, ``#``
comment lines, quoted cells and a delimiter ending every row are read too; an empty file, or a
header with no rows, is named as such.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .._files import atomic_write
from .._toml import load_toml
from ..errors import ConfigError, LogError
from .log import SIGNALS, JointLog

__all__ = ["DELIMITERS", "TIME_UNITS", "parse_columns", "read_csv", "write_csv"]

#: The cell separators a CSV may use.
DELIMITERS = (",", ";", "\t")

#: Seconds per unit of the time column.
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}


def parse_columns(spec: str | Path | dict, n: int, source: Any = "--columns") -> tuple[dict[str, list[int]], str | None]:
    """A column map: signal → n column indices (0-based), and the time unit if the map gives one.

    ``spec`` is ``"t,q:1-6,tau:7-12"``, a path to a TOML file with a ``[columns]`` table, or
    that table as a dict. Every signal but ``t`` needs n columns (the robot's joints, in order).
    """
    unit = None
    if isinstance(spec, (str, Path)) and str(spec).endswith(".toml"):
        data = load_toml(Path(spec))
        source = str(spec)
        if "columns" not in data or not isinstance(data["columns"], dict):
            raise ConfigError(source, "columns", data.get("columns"), "a [columns] table")
        spec = data["columns"]
    if isinstance(spec, dict):
        items = []
        for key, val in spec.items():
            if key == "time_unit":
                unit = val
                continue
            if isinstance(val, int) and not isinstance(val, bool):
                items.append((key, val, val))
            elif isinstance(val, list) and len(val) == 2 and all(isinstance(x, int) and not isinstance(x, bool) for x in val):
                items.append((key, val[0], val[1]))
            else:
                raise ConfigError(source, f"columns.{key}", val, "a column index or [first, last] (0-based, inclusive)")
    else:
        items = []
        for part in (p.strip() for p in str(spec).split(",") if p.strip()):
            m = re.fullmatch(r"([a-z_]+)(?::(\d+)(?:-(\d+))?)?", part)
            if not m:
                raise ConfigError(source, "columns", part, "entries like 't', 't:0', 'q:1-6' (0-based, inclusive ranges)")
            name, a, b = m.group(1), m.group(2), m.group(3)
            if a is None:
                if name != "t":
                    raise ConfigError(source, "columns", part, f"'{name}:FIRST-LAST' with the {n} columns of the joints")
                a = "0"
            items.append((name, int(a), int(b if b is not None else a)))
    out: dict[str, list[int]] = {}
    for name, a, b in items:
        if name != "t" and name not in SIGNALS:
            raise ConfigError(source, "columns", name, "'t' or one of " + ", ".join(SIGNALS))
        if name in out:
            raise ConfigError(source, "columns", name, "each signal once")
        cols = list(range(a, b + 1))
        want = 1 if name == "t" else n
        if len(cols) != want:
            raise ConfigError(source, f"columns.{name}", f"{a}-{b}", f"{want} column(s) ({'time' if name == 't' else f'one per joint, n = {n}'})")
        taken = next((other for other, c in out.items() if set(c) & set(cols)), None)
        if taken is not None:
            raise ConfigError(source, f"columns.{name}", f"{a}-{b}", f"columns not already given to '{taken}' "
                                                                     f"({out[taken][0]}-{out[taken][-1]})")
        out[name] = cols
    if "t" not in out or "q" not in out:
        raise ConfigError(source, "columns", spec, "at least 't' and 'q' columns")
    if unit is not None and unit not in TIME_UNITS:
        raise ConfigError(source, "columns.time_unit", unit, "one of " + ", ".join(TIME_UNITS))
    return out, unit


def _load_table(path: Path, skip: int, delimiter: str, decimal_comma: bool, quoted: bool = False,
                width: int | None = None) -> np.ndarray:
    import warnings

    def number(cell: str) -> float:
        cell = cell.strip().strip('"').strip("'")
        return float(cell.replace(",", ".") if decimal_comma else cell)

    try:
        with open(path, "r", encoding="utf-8-sig") as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)      # "input contained no data": the caller names it
            data = np.loadtxt(fh, delimiter=delimiter, skiprows=skip, ndmin=2,
                              converters=number if (decimal_comma or quoted) else None,
                              usecols=None if width is None else range(width))
    except UnicodeDecodeError as exc:
        raise LogError(path, f"not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    except ValueError as exc:
        hint = "" if delimiter != "," else " (a table separated otherwise: give its delimiter, e.g. --delimiter ';')"
        raise LogError(path, f"not a table of numbers: {exc}{hint}") from None
    if data.shape[0] == 0:
        raise LogError(path, "no rows of data" + (" after the header" if skip else ""))
    return data


def _head(path: Path) -> tuple[list[str], int]:
    """The first two lines that are not ``#`` comments (a BOM dropped), and how many comment lines came before."""
    head, comments = [], 0
    try:
        with open(path, "r", encoding="utf-8-sig") as fh:      # Excel's "CSV UTF-8" starts with a BOM
            for line in fh:
                if not head and line.lstrip().startswith("#"):
                    comments += 1
                    continue
                head.append(line)
                if len(head) == 2:
                    break
    except UnicodeDecodeError as exc:
        raise LogError(path, f"not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    if not head or not head[0].strip():
        raise LogError(path, "empty file" + (f" ({comments} comment line(s) only)" if comments else ""))
    return head + [""] * (2 - len(head)), comments


def _delimiter(path: Path, lines: list[str], delimiter: str | None) -> tuple[str, bool]:
    """The cell separator (given, or the first of :data:`DELIMITERS` the first line holds) and whether the numbers
    have decimal commas (a semicolon or tab table whose first data row holds a comma)."""
    if delimiter is not None:
        if delimiter not in DELIMITERS:
            raise LogError(path, f"delimiter {delimiter!r}: expected one of {', '.join(map(repr, DELIMITERS))}")
        sep = delimiter
    else:
        sep = next((d for d in DELIMITERS if d in lines[0]), ",")
    data_row = next((ln for ln in lines[1:] if ln.strip()), lines[0])
    return sep, sep != "," and "," in data_row


def read_csv(path: str | Path, *, columns: str | Path | dict | None = None, joint_names: Sequence[str] | None = None,
             time_unit: str | None = None, delimiter: str | None = None) -> JointLog:
    """Read a joint log from CSV.

    Args:
        path: The file.
        columns: A column map (see the module docstring), for tables not in nsmo's format;
            needs ``joint_names``.
        joint_names: The robot's joint names, in the order of the mapped columns.
        time_unit: Unit of the time column: ``"s"`` (default), ``"ms"``, ``"us"`` or ``"ns"``.
        delimiter: ``","``, ``";"`` or ``"\\t"``; default: the one the first line holds (module docstring).

    Raises:
        LogError: Missing file or column, text that is not numbers, NaN, bad time stamps.
    """
    path = Path(path)
    if not path.is_file():
        raise LogError(path, "file not found")
    lines, comments = _head(path)
    sep, decimal_comma = _delimiter(path, lines, delimiter)
    cells = [c.strip().strip('"').strip("'") for c in lines[0].strip().split(sep)]
    width = len(cells) - 1 if len(cells) > 1 and cells[-1] == "" else None     # a delimiter ending every row
    cells = cells[:width]
    quoted = '"' in lines[1] or "'" in lines[1]
    has_header = any(_not_number(c) for c in cells)
    skip = comments + int(has_header)
    notes = []
    if columns is not None:
        if joint_names is None:
            raise LogError(path, "a column map needs the robot's joint names (give --robot)")
        cmap, unit = parse_columns(columns, len(joint_names))
        time_unit = time_unit or unit
        data = _load_table(path, skip, sep, decimal_comma, quoted, width)
        width = data.shape[1]
        over = [c for cols in cmap.values() for c in cols if c >= width]
        if over:
            raise LogError(path, f"column {over[0]} of the column map is beyond the table's {width} columns (0-based)")
        names = tuple(joint_names)
        sig = {k: data[:, cols] for k, cols in cmap.items() if k != "t"}
        t = data[:, cmap["t"][0]]
    else:
        if not has_header:
            raise LogError(path, "no header row: give a column map (--columns 't,q:1-6,tau:7-12', 0-based)")
        data = _load_table(path, skip, sep, decimal_comma, quoted, width)
        if data.shape[1] != len(cells):
            raise LogError(path, f"the header has {len(cells)} columns, the rows {data.shape[1]}")
        if "t" not in cells:
            raise LogError(path, f"no 't' column (time, s) in the header {cells}")
        groups: dict[str, dict[str, int]] = {}
        ignored = []
        for i, c in enumerate(cells):
            kind, dot, joint = c.partition(".")
            if c == "t":
                continue
            if dot and kind in SIGNALS and joint:
                if joint in groups.setdefault(kind, {}):
                    raise LogError(path, f"column '{c}' appears twice")
                groups[kind][joint] = i
            else:
                ignored.append(c)
        if "q" not in groups:
            raise LogError(path, f"no position columns 'q.<joint>' in the header {cells}")
        names = tuple(groups["q"])
        for kind, cols in groups.items():
            if set(cols) != set(names):
                missing = [j for j in names if j not in cols]
                raise LogError(path, f"column(s) {[f'{kind}.{j}' for j in missing] or list(cols)} missing: every "
                                     f"signal needs a column per joint {list(names)}")
        sig = {k: data[:, [cols[j] for j in names]] for k, cols in groups.items()}
        t = data[:, cells.index("t")]
        if ignored:
            notes.append(f"ignored columns {ignored}")
    unit = time_unit or "s"
    if unit not in TIME_UNITS:
        raise LogError(path, f"time unit {unit!r}: expected one of {', '.join(TIME_UNITS)}")
    return JointLog(t * TIME_UNITS[unit], joint_names=names, source=str(path), notes=notes, **sig)


def _not_number(cell: str) -> bool:
    try:
        float(cell)
        return False
    except ValueError:
        return True


def write_csv(log: JointLog, path: str | Path) -> Path:
    """Write ``log`` in nsmo's CSV format (every digit kept: reading it back gives the same numbers)."""
    path = Path(path)
    sig = log.signals()
    header = ["t"] + [f"{k}.{j}" for k in sig for j in log.joint_names]
    table = np.column_stack([log.t] + list(sig.values()))
    return atomic_write(path, lambda tmp: np.savetxt(tmp, table, delimiter=",", header=",".join(header), comments="",
                                                     fmt="%.17g"))
