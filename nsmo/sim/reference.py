"""The nominal reference trajectory q_d(t) of a run, with its first two derivatives."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError

__all__ = ["Reference", "read_trajectory"]


@dataclass
class Reference:
    """The nominal reference trajectory q_d(t) with its derivatives.

    ``sinusoid``: q_d = offset + amplitude · sin(omega · t + phase) per joint (the paper's
    Section IV reference). ``waypoints``: quintic segments with zero velocity and
    acceleration at each waypoint. ``trajectory``: samples (times, positions, velocities,
    accelerations), e.g. an ``nsmo excite`` CSV, interpolated linearly and held at rest after
    the last one. ``fourier``: an excitation's finite Fourier series
    (:class:`nsmo.identify.excite.FourierTrajectory`, in ``series``).
    """

    kind: str
    amplitude: np.ndarray | None = None
    omega: np.ndarray | None = None
    phase: np.ndarray | None = None
    offset: np.ndarray | None = None
    times: np.ndarray | None = None
    positions: np.ndarray | None = None
    velocities: np.ndarray | None = None
    accelerations: np.ndarray | None = None
    series: object = None

    def __call__(self, t: float):
        """q_d, q̇_d, q̈_d at time t."""
        q, v, a = self.sample(np.array([float(t)]))
        return q[0], v[0], a[0]

    def sample(self, t: np.ndarray):
        """q_d, q̇_d, q̈_d at the times t (shape (m,)), each of shape (m, n): a whole run at once."""
        t = np.asarray(t, dtype=float)[:, None]
        if self.kind == "sinusoid":
            arg = self.omega * t + self.phase
            s, c = np.sin(arg), np.cos(arg)
            return (self.offset + self.amplitude * s, self.amplitude * self.omega * c,
                    -self.amplitude * self.omega**2 * s)
        if self.kind == "fourier":
            return self.series.sample(t[:, 0])
        if self.kind == "trajectory":
            T, tt = self.times, t[:, 0]
            after = (tt > T[-1])[:, None]
            q = np.column_stack([np.interp(tt, T, self.positions[:, j]) for j in range(self.positions.shape[1])])
            v, a = (np.where(after, 0.0, np.column_stack([np.interp(tt, T, X[:, j]) for j in range(X.shape[1])]))
                    for X in (self.velocities, self.accelerations))
            return q, v, a
        T, P = self.times, self.positions
        i = np.clip(np.searchsorted(T, t[:, 0], side="right") - 1, 0, len(T) - 2)
        h = (T[i + 1] - T[i])[:, None]
        s = np.clip((t - T[i][:, None]) / h, 0.0, 1.0)    # held at the first and last waypoint
        d = P[i + 1] - P[i]
        b = 10 * s**3 - 15 * s**4 + 6 * s**5
        db = (30 * s**2 - 60 * s**3 + 30 * s**4) / h
        ddb = (60 * s - 180 * s**2 + 120 * s**3) / h**2
        return P[i] + d * b, d * db, d * ddb


def read_trajectory(path: str | Path, joint_names, *, source=("argument", "file")) -> Reference:
    """A sampled trajectory as a reference: a CSV with header ``t, q.<joint>..., v.<joint>..., a.<joint>...``
    (what ``nsmo excite`` writes), joints by name in any order; ``v`` and ``a`` columns are optional
    (central differences of q then)."""
    src, key = source
    path = Path(path)
    try:
        with open(path, encoding="utf-8") as fh:
            header = [c.strip() for c in fh.readline().strip().split(",")]
            data = np.loadtxt(fh, delimiter=",", ndmin=2)
    except FileNotFoundError:
        raise ConfigError(src, key, str(path), "an existing trajectory CSV file") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ConfigError(src, key, str(path), f"a CSV of numbers with a header t, q.<joint>, ... ({exc})") from None
    cols = {c: i for i, c in enumerate(header)}
    missing = [c for c in ["t"] + [f"q.{j}" for j in joint_names] if c not in cols]
    if missing or data.shape[1] != len(header) or data.shape[0] < 2:
        raise ConfigError(src, key, str(path), f"a CSV with the columns t, q.<joint> for {list(joint_names)} "
                                               f"and at least 2 rows (missing: {missing})")
    t = data[:, cols["t"]]
    if not np.isfinite(data).all() or np.any(np.diff(t) <= 0):
        raise ConfigError(src, key, str(path), "finite numbers and strictly increasing times")

    def block(kind):
        if all(f"{kind}.{j}" in cols for j in joint_names):
            return data[:, [cols[f"{kind}.{j}"] for j in joint_names]]
        return None

    q = block("q")
    v = block("v")
    v = np.gradient(q, t, axis=0) if v is None else v
    a = block("a")
    a = np.gradient(v, t, axis=0) if a is None else a
    return Reference("trajectory", times=t - t[0], positions=q, velocities=v, accelerations=a)
