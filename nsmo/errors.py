"""Exceptions raised by nsmo.

Every error nsmo raises on bad input derives from :class:`NsmoError`, so a
caller (and the command line, which prints the message and exits with status
2) can catch them all at once. Each subclass carries the context that made it:
the file, key, joint, value or solver status.
"""

from __future__ import annotations

from typing import Any


class NsmoError(Exception):
    """Base class of every error raised by nsmo on bad input or infeasible requests."""


class UrdfError(NsmoError, ValueError):
    """A robot description cannot be loaded or is not a fixed-base manipulator.

    Attributes:
        path: The file (or robot name) that was being loaded.
    """

    def __init__(self, path: Any, message: str):
        self.path = str(path)
        super().__init__(f"{self.path}: {message}")


class ConfigError(NsmoError, ValueError):
    """A configuration value (sidecar TOML, keyword argument, scenario key) is invalid.

    Attributes:
        source: Where the value came from (file path or "argument").
        key: The offending key.
        value: The offending value.
    """

    def __init__(self, source: Any, key: str, value: Any, expected: str):
        self.source = str(source)
        self.key = key
        self.value = value
        self.expected = expected
        super().__init__(f"{self.source}: key '{key}' = {value!r}: expected {expected}")


class UnknownNameError(NsmoError, KeyError):
    """A joint, frame, robot or scenario name does not exist.

    Attributes:
        kind: What kind of name it is ("joint", "frame", "robot", ...).
        name: The name that was asked for.
        known: The names that exist.
    """

    def __init__(self, kind: str, name: str, known: list[str] | tuple[str, ...]):
        self.kind = kind
        self.name = name
        self.known = list(known)
        shown = ", ".join(self.known[:40]) + (" ..." if len(self.known) > 40 else "")
        super().__init__(f"unknown {kind} '{name}'; known: {shown}")

    def __str__(self) -> str:  # KeyError would otherwise repr() the message
        return self.args[0]


class InputError(NsmoError, ValueError):
    """An array argument has the wrong shape or contains NaN/inf.

    Attributes:
        name: The argument's name.
        expected: The expected shape, as text.
    """

    def __init__(self, name: str, message: str):
        self.name = name
        super().__init__(f"{name}: {message}")


class LogError(NsmoError, ValueError):
    """A recorded log (CSV, NPZ, ROS bag) cannot be used: a missing column, joint or topic, bad time stamps, NaN.

    Attributes:
        source: The file (and, where it helps, the column, row or topic), as text.
    """

    def __init__(self, source: Any, message: str):
        self.source = str(source)
        super().__init__(f"{self.source}: {message}")


class IdentificationError(NsmoError, ValueError):
    """Identification cannot give a trustworthy model: the data does not excite the arm, a solver failed.

    Attributes:
        status: Solver status, if a solver was involved.
    """

    def __init__(self, message: str, *, status: str | None = None):
        self.status = status
        super().__init__(message + ("" if status is None else f" (solver status: {status})"))


class CalibrationError(NsmoError, ValueError):
    """The calibration data cannot give trustworthy thresholds (too short, a contact in it).

    Attributes:
        joint: The joint whose data was refused, if one was.
        time: The time (s) of the sample that was refused, if one was.
    """

    def __init__(self, message: str, *, joint: str | None = None, time: float | None = None):
        self.joint = joint
        self.time = time
        super().__init__(message)


class ArmError(NsmoError):
    """A robot's interface refused or ended the control session (unreachable, a reflex, a lost connection).

    Attributes:
        address: The arm's address (``franka://HOST``, ``sim://SCENARIO``).
    """

    def __init__(self, address: str, message: str):
        self.address = address
        super().__init__(f"{address}: {message}")


class DesignError(NsmoError, ValueError):
    """A design request is infeasible or ill-posed.

    Attributes:
        eigenvalues: Eigenvalues of the offending matrix, if any.
        status: Solver status, if a solver was involved.
    """

    def __init__(self, message: str, *, eigenvalues: Any = None, status: str | None = None):
        self.eigenvalues = eigenvalues
        self.status = status
        extra = []
        if eigenvalues is not None:
            extra.append("eigenvalues: " + ", ".join(_fmt_complex(e) for e in eigenvalues))
        if status is not None:
            extra.append(f"solver status: {status}")
        super().__init__(message + ("" if not extra else " (" + "; ".join(extra) + ")"))


def _fmt_complex(z: complex) -> str:
    z = complex(z)
    if abs(z.imag) < 1e-9 * max(1.0, abs(z.real)):
        return f"{z.real:.4g}"
    return f"{z.real:.4g}{z.imag:+.4g}j"


class MissingMeshWarning(UserWarning):
    """A mesh referenced by a URDF was not found; dynamics still load."""
