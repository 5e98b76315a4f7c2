r"""A recorded joint log: time, positions, torques (or motor currents), optional velocities and commands.

Readers (:mod:`nsmo.io.csv`, :mod:`nsmo.io.npz`, :mod:`nsmo.io.bag`) return a
:class:`JointLog` whose columns carry the *file's* joint names and order. Two steps make it
fit a robot and the observer:

1. :meth:`JointLog.for_robot` picks the robot's joints by name, in the URDF's order (extra
   joints, e.g. a gripper, are dropped; a missing joint is a :class:`~nsmo.LogError`), and
   turns currents into joint torques, :math:`\tau_i = s_i\,k_i\,i_i` with the drive gain
   :math:`k_i` (N m/A: motor constant × gear ratio) and the sign :math:`s_i = \pm 1`
   (the sidecar keys ``drive_gain`` and ``torque_sign``; the sign also applies to logged torques).
2. :meth:`JointLog.resample` puts the samples on a uniform grid (the median period, or a
   given rate) by linear interpolation, and refuses gaps longer than ``max_gap`` periods
   (or splits the log there, :meth:`JointLog.split_gaps`).

**Jittered stamps.** A robot samples its encoders on its own real-time clock; a ROS driver
stamps each message when the PC receives it, tens of microseconds off. Interpolating at such
stamps puts each position at the wrong time by the jitter e, an error q̇·e that the observer
amplifies by about ω³ (its bandwidth cubed); the same samples with their true stamps are
estimated as if there were no jitter (docs/logs.md's table, ``python benchmarks/stamp_jitter.py``).
So with ``stamps="auto"`` (the default) a log whose stamps all lie within 0.3 periods of a
regular grid is taken to be sampled periodically: the samples are placed on the grid fitted to
their stamps (least squares; a missing sample leaves a hole that is interpolated), which removes
the jitter. Stamps further off are used as they are (``"measured"``, which is right for an arm
that samples irregularly and stamps each sample when it is taken). Calibrate on logs recorded
the same way as the logs you estimate.

The convention of ``tau``: row k holds the torque the drives applied at t_k, i.e. over
[t_k, t_k+1) for a zero-order-hold drive; the observer's update at t_k uses row k − 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import LogError

__all__ = ["MIN_SAMPLES", "JointLog", "SIGNALS"]

#: A log is resampled to at most this many times its own rate.
MAX_UPSAMPLE = 10.0

#: A log needs at least this many samples (after resampling) to be estimated on.
MIN_SAMPLES = 10
#: The per-joint signals a log may carry, and what they mean.
SIGNALS = {
    "q": "joint positions, rad (m)",
    "tau": "joint torques the drives applied, N m (N)",
    "current": "motor currents, A (converted with drive_gain and torque_sign)",
    "v": "measured joint velocities, rad/s (m/s)",
    "tau_cmd": "commanded joint torques, N m (N)",
}


#: Plausible sample rates of a joint log, Hz: outside them the time column is in another unit than assumed.
RATE_RANGE = (5.0, 100_000.0)


def _plausible_positions(source, q: np.ndarray, robot) -> None:
    """Refuse positions further than one range beyond a joint's limits (a log in degrees reads 57 times too far),
    naming the joint and, where the values in degrees would fit, saying so."""
    lo, hi = robot.q_min, robot.q_max
    span = hi - lo
    for j, name in enumerate(robot.joint_names):
        if not np.isfinite(span[j]) or span[j] <= 0:
            continue                                    # a continuous joint: any angle is a position
        qmin, qmax = float(q[:, j].min()), float(q[:, j].max())
        if qmin >= lo[j] - span[j] and qmax <= hi[j] + span[j]:
            continue
        deg = np.deg2rad([qmin, qmax])
        hint = (" The values fit the limits in degrees: convert the log to radians." if deg[0] >= lo[j] - 0.1 * span[j]
                and deg[1] <= hi[j] + 0.1 * span[j] and robot.joint_types[j] != "prismatic" else "")
        raise LogError(source, f"joint {name}: positions {qmin:.4g} .. {qmax:.4g}, beyond its limits "
                               f"[{lo[j]:.4g}, {hi[j]:.4g}] by more than their range.{hint}")


def _plausible_rate(source, t: np.ndarray) -> None:
    """Refuse a median rate outside :data:`RATE_RANGE`, with the time unit that would make it plausible."""
    if t.shape[0] < 2:
        return
    rate = 1.0 / float(np.median(np.diff(t)))
    if RATE_RANGE[0] <= rate <= RATE_RANGE[1]:
        return
    guess = next((f"--time-unit {u} would make it {rate * f:.6g} Hz" for u, f in (("ms", 1e3), ("us", 1e6), ("ns", 1e9))
                  if RATE_RANGE[0] <= rate * f <= RATE_RANGE[1]), None) if rate < RATE_RANGE[0] else None
    raise LogError(source, f"{t.shape[0]} samples at {rate:.6g} Hz over {float(t[-1] - t[0]):.6g} s: not a joint "
                           f"log's rate ({RATE_RANGE[0]:g} to {RATE_RANGE[1]:g} Hz); is the time column in another "
                           f"unit?" + (f" ({guess})" if guess else ""))


def _numbers(value, name: str, source) -> np.ndarray:
    """``value`` as a float array, or a LogError naming the signal (an NPZ whose t holds strings, say)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        kind = getattr(np.asarray(value), "dtype", type(value))
        raise LogError(source, f"'{name}' is not numbers (it holds {kind})") from None


@dataclass
class JointLog:
    """Time series of one arm's joints.

    Attributes:
        t: Sample times, s, strictly increasing (m,).
        q: Joint positions (m, n).
        joint_names: The n joint names of the columns.
        tau: Joint torques applied (m, n), or ``None`` if the log has currents instead.
        current: Motor currents (m, n), or ``None``.
        v: Measured joint velocities (m, n), or ``None``.
        tau_cmd: Commanded torques (m, n), or ``None``.
        source: Where the log came from (file name), for messages.
        notes: What was done to it (resampling, gaps, conversions), for reports.
    """

    t: np.ndarray
    q: np.ndarray
    joint_names: tuple
    tau: np.ndarray | None = None
    current: np.ndarray | None = None
    v: np.ndarray | None = None
    tau_cmd: np.ndarray | None = None
    source: str = "log"
    notes: list = field(default_factory=list)

    def __post_init__(self):
        src = self.source
        self.joint_names = tuple(str(j) for j in self.joint_names)
        n = len(self.joint_names)
        if len(set(self.joint_names)) != n:
            dup = sorted({j for j in self.joint_names if self.joint_names.count(j) > 1})
            raise LogError(src, f"joint(s) {dup} appear more than once")
        self.t = _numbers(self.t, "t", src).reshape(-1)
        m = self.t.shape[0]
        for name in ("q", *(k for k in SIGNALS if k != "q")):
            val = getattr(self, name)
            if val is None:
                continue
            arr = _numbers(val, name, src)
            if arr.ndim == 1 and n == 1:
                arr = arr.reshape(-1, 1)
            if arr.shape != (m, n):
                raise LogError(src, f"'{name}' has shape {arr.shape}, expected ({m}, {n}): {m} samples of the joints "
                                    f"{list(self.joint_names)}")
            bad = ~np.isfinite(arr)
            if bad.any():
                row, col = (int(x) for x in np.argwhere(bad)[0])
                raise LogError(src, f"'{name}.{self.joint_names[col]}' is NaN or inf at row {row} "
                                    f"(t = {self.t[row]:g} s; {int(bad.any(axis=1).sum())} rows have such values)")
            setattr(self, name, arr)
        if self.tau is None and self.current is None:
            raise LogError(src, "no torque and no current: a log needs 'tau' (joint torques) or 'current' (motor currents)")
        if not np.isfinite(self.t).all():
            row = int(np.nonzero(~np.isfinite(self.t))[0][0])
            raise LogError(src, f"time is NaN or inf at row {row}")
        if m < MIN_SAMPLES:
            raise LogError(src, f"only {m} samples; at least {MIN_SAMPLES} are needed")
        d = np.diff(self.t)
        if (d == 0).any():
            row = int(np.nonzero(d == 0)[0][0]) + 1
            raise LogError(src, f"duplicate time stamp at row {row} (t = {self.t[row]!r} s, as the row before it)")
        if (d < 0).any():
            row = int(np.nonzero(d < 0)[0][0]) + 1
            raise LogError(src, f"time goes backwards at row {row} (t = {self.t[row]!r} s after {self.t[row - 1]!r} s)")

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        return len(self.joint_names)

    def __len__(self) -> int:
        return self.t.shape[0]

    @property
    def period(self) -> float:
        """The median sample period, s."""
        return float(np.median(np.diff(self.t)))

    @property
    def rate(self) -> float:
        """The median sample rate, Hz."""
        return 1.0 / self.period

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def uniform(self) -> bool:
        """Whether every period equals the median one to 10⁻⁶ of it (or to what float64 resolves at the stamps'
        size: a bag's epoch stamps, 1.7·10⁹ s, resolve 0.24 µs)."""
        d = np.diff(self.t)
        tol = max(1e-6 * self.period, 4 * float(np.spacing(np.abs(self.t).max())))
        return bool(np.abs(d - self.period).max() <= tol)

    def signals(self) -> dict[str, np.ndarray]:
        """The per-joint signals present, by name."""
        return {k: getattr(self, k) for k in SIGNALS if getattr(self, k) is not None}

    # ------------------------------------------------------------------ fitting a robot
    def for_robot(self, robot, *, drive_gain=None, torque_sign=None) -> "JointLog":
        """The log with the robot's joints in its order, and joint torques in ``tau``.

        Args:
            robot: The :class:`nsmo.Robot`.
            drive_gain: Per joint N m/A, overriding the robot's sidecar ``drive_gain``.
            torque_sign: Per joint ±1, overriding the robot's ``torque_sign``.

        Raises:
            LogError: A robot joint is not in the log, or the log has currents and a joint's
                drive gain is unknown.
        """
        from ..model.sidecar import per_joint, positive, unit_sign

        names = list(self.joint_names)
        missing = [j for j in robot.joint_names if j not in names]
        if missing:
            raise LogError(self.source, f"joint(s) {missing} of robot '{robot.name}' are not in the log "
                                        f"(it has {names})")
        idx = [names.index(j) for j in robot.joint_names]
        extra = [j for j in names if j not in robot.joint_names]
        gain = robot.drive_gain if drive_gain is None else per_joint(
            drive_gain, robot.joint_names, "drive_gain", "argument", np.full(robot.n, np.nan), positive)
        sign = robot.torque_sign if torque_sign is None else per_joint(
            torque_sign, robot.joint_names, "torque_sign", "argument", np.ones(robot.n), unit_sign)
        notes = list(self.notes)
        if extra:
            notes.append(f"ignored joints not in the robot: {extra}")
        sig = {k: v[:, idx] for k, v in self.signals().items()}
        if "tau" in sig:
            tau = sig["tau"] * sign
            if "current" in sig:
                notes.append("used the logged torques; the currents are ignored")
        else:
            unknown = [j for j, g in zip(robot.joint_names, gain) if not np.isfinite(g)]
            if unknown:
                raise LogError(self.source, f"the log has motor currents but no drive gain for joint(s) {unknown}: set "
                                            "'drive_gain' (N m/A, motor constant x gear ratio) in the robot's sidecar "
                                            "or pass --drive-gain")
            tau = sig["current"] * gain * sign
            notes.append(f"torque = torque_sign * drive_gain * current (gains {gain.tolist()} N m/A)")
        if np.any(sign < 0):
            notes.append(f"torque signs {sign.tolist()}")
        _plausible_positions(self.source, sig["q"], robot)
        _plausible_rate(self.source, self.t)
        return JointLog(self.t, sig["q"], robot.joint_names, tau=tau, v=sig.get("v"),
                        tau_cmd=None if "tau_cmd" not in sig else sig["tau_cmd"] * sign, source=self.source, notes=notes)

    # ------------------------------------------------------------------ time
    def gaps(self, max_gap: float = 5.0, period: float | None = None) -> list[tuple[int, float]]:
        """(row after the gap, gap length in s) of every interval longer than ``max_gap`` periods."""
        T = self.period if period is None else period
        d = np.diff(self.t)
        return [(int(i) + 1, float(d[i])) for i in np.nonzero(d > max_gap * T)[0]]

    def split_gaps(self, max_gap: float = 5.0) -> list["JointLog"]:
        """The log cut at every gap longer than ``max_gap`` periods (pieces shorter than
        :data:`MIN_SAMPLES` are dropped; their rows are named in the pieces' notes)."""
        T = self.period
        cuts = [0] + [r for r, _ in self.gaps(max_gap, T)] + [len(self)]
        pieces, dropped = [], []
        for a, b in zip(cuts[:-1], cuts[1:]):
            if b - a < MIN_SAMPLES:
                dropped.append((a, b))
                continue
            sig = {k: v[a:b] for k, v in self.signals().items()}
            note = f"piece {len(pieces) + 1}: rows {a}..{b - 1} (t = {self.t[a]:.6g}..{self.t[b - 1]:.6g} s)"
            pieces.append(JointLog(self.t[a:b], joint_names=self.joint_names, source=self.source,
                                   notes=self.notes + [note], **sig))
        if dropped:
            for p in pieces:
                p.notes.append(f"dropped pieces shorter than {MIN_SAMPLES} samples: rows {dropped}")
        if not pieces:
            raise LogError(self.source, f"no piece between gaps has {MIN_SAMPLES} samples")
        return pieces

    def resample(self, rate: float | None = None, *, max_gap: float = 5.0, stamps: str = "auto") -> "JointLog":
        """The log on a uniform grid t₀ + k/rate (default rate: 1 / the median period).

        Positions, torques and the other signals are interpolated linearly. A log that is
        already uniform at that rate is returned as it is (no interpolation).

        Args:
            rate: The grid's rate, Hz (default: the samples' own).
            max_gap: Longest tolerated interval, in periods.
            stamps: ``"auto"`` (default): periodic samples with jittered stamps are put on the grid fitted to
                their stamps when every stamp is within 0.3 periods of it (module docstring), else the stamps are
                used as they are; ``"regular"``: the same, refused when a stamp is further off; ``"measured"``:
                the stamps as they are.

        Raises:
            LogError: An interval longer than ``max_gap`` periods (say where; use
                :meth:`split_gaps` first to estimate the pieces apart), a non-positive rate,
                fewer than :data:`MIN_SAMPLES` samples on the grid, or ``stamps="regular"`` on stamps that are
                not near a regular grid.
        """
        if stamps not in ("auto", "regular", "measured"):
            raise LogError(self.source, f"stamps {stamps!r}: expected 'auto', 'regular' or 'measured'")
        if not (np.isfinite(max_gap) and max_gap >= 1):
            raise LogError(self.source, f"max gap {max_gap!r}: expected a number of periods >= 1")
        if rate is not None and np.isfinite(rate) and rate > MAX_UPSAMPLE * self.rate:
            raise LogError(self.source, f"rate {rate:g} Hz: more than {MAX_UPSAMPLE:g} times the log's own "
                                        f"{self.rate:.6g} Hz (resampling would invent the samples between)")
        if stamps != "measured" and not self.uniform and not self.gaps(max_gap, self.period):
            regular = self._regular_stamps(stamps == "regular")
            if regular is not None:
                return regular.resample(rate, max_gap=max_gap, stamps="measured")
        if rate is not None and not (np.isfinite(rate) and rate > 0):
            raise LogError(self.source, f"rate {rate!r}: expected a positive sample rate in Hz")
        T = self.period if rate is None else 1.0 / float(rate)
        gaps = self.gaps(max_gap, self.period)
        if gaps:
            row, length = gaps[0]
            raise LogError(self.source, f"{len(gaps)} gap(s) longer than {max_gap:g} periods ({max_gap * self.period:.4g} s), "
                                        f"the first {length:.4g} s long before row {row} (t = {self.t[row]:.6g} s); "
                                        "split the log there (--gaps split) or raise the limit")
        if rate is None and self.uniform:
            return self
        m = int(np.floor(self.duration / T + 1e-9)) + 1
        if m < MIN_SAMPLES:
            raise LogError(self.source, f"only {m} samples at {1 / T:g} Hz; at least {MIN_SAMPLES} are needed")
        grid = self.t[0] + np.arange(m) * T
        sig = {k: np.column_stack([np.interp(grid, self.t, v[:, j]) for j in range(self.n)])
               for k, v in self.signals().items()}
        jitter = float(np.abs(np.diff(self.t) - self.period).max())
        note = (f"resampled from {len(self)} samples (median period {self.period * 1e3:.4g} ms, largest deviation "
                f"{jitter * 1e3:.3g} ms) to {m} at {1 / T:.6g} Hz")
        return replace(self, t=grid, notes=self.notes + [note], **sig)

    def _regular_stamps(self, required: bool) -> "JointLog | None":
        """The log with its samples on the regular grid fitted to its stamps (t_i ≈ t₀ + k_i T, k_i the nearest
        index), or ``None`` (``required``: a LogError) when a stamp is 0.3 periods or more off it."""
        T0 = self.period
        k = np.concatenate([[0.0], np.cumsum(np.rint(np.diff(self.t) / T0))])   # per step: no drift of a biased T0
        A = np.column_stack([np.ones_like(k), k])
        (t0, T), *_ = np.linalg.lstsq(A, self.t - self.t[0], rcond=None)
        off = float(np.abs(self.t - self.t[0] - (t0 + k * T)).max()) if T > 0 else np.inf
        if off >= 0.3 * T0 or (np.diff(k) < 1).any():
            if required:
                raise LogError(self.source, f"stamps up to {off * 1e3:.3g} ms off the regular grid of "
                                            f"{T0 * 1e3:.4g} ms: not periodic samples (give stamps 'measured')")
            return None
        note = (f"stamps jitter by up to {off * 1e6:.3g} us around a regular grid of {T * 1e3:.6g} ms: samples placed "
                "on the grid (periodic sampling, jittered stamps; stamps 'measured' to use them as they are)")
        grid = self.t[0] + t0 + k * T
        return replace(self, t=grid, notes=self.notes + [note])
