"""The nominal reference trajectory q_d(t) of a run, with its first two derivatives."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Reference"]


@dataclass
class Reference:
    """The nominal reference trajectory q_d(t) with its derivatives.

    ``sinusoid``: q_d = offset + amplitude · sin(omega · t + phase) per joint (the paper's
    Section IV reference). ``waypoints``: quintic segments with zero velocity and
    acceleration at each waypoint.
    """

    kind: str
    amplitude: np.ndarray | None = None
    omega: np.ndarray | None = None
    phase: np.ndarray | None = None
    offset: np.ndarray | None = None
    times: np.ndarray | None = None
    positions: np.ndarray | None = None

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
        T, P = self.times, self.positions
        i = np.clip(np.searchsorted(T, t[:, 0], side="right") - 1, 0, len(T) - 2)
        h = (T[i + 1] - T[i])[:, None]
        s = np.clip((t - T[i][:, None]) / h, 0.0, 1.0)    # held at the first and last waypoint
        d = P[i + 1] - P[i]
        b = 10 * s**3 - 15 * s**4 + 6 * s**5
        db = (30 * s**2 - 60 * s**3 + 30 * s**4) / h
        ddb = (60 * s - 180 * s**2 + 120 * s**3) / h**2
        return P[i] + d * b, d * db, d * ddb
