r"""The observer and the disturbance flags run offline over a recorded log (``nsmo estimate``).

For every piece of the log (one, or one per stretch between gaps) the sliding mode observer
(eqs. 12–18) is started at the first reading and advanced sample by sample exactly as
:class:`nsmo.ControlCycle` does on line: at t_k it gets the position q_k and the torque
that acted over the period that just ended, τ_{k−1}. The flags are Fig. 5's (:func:`nsmo.detect.flag.flag_record`,
the loop calibration's false-alarm count runs too), with the
thresholds, debounce, hysteresis and hold of a :class:`~nsmo.ProtectionParams`. A dynamic
threshold's terms use q̂̇ (as on line), the logged torque of the last period for c_u, and for
c_a, in place of the reference acceleration q̈_d a log does not hold, the acceleration of the
logged motion (second difference of q after a zero-phase 4th-order Butterworth at 20 Hz, or a
tenth of the rate): an arm that tracks its reference has q̈ ≈ q̈_d.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._signal import default_cutoff, intervals, lowpass
from ..design import RATE_LIMIT, ObserverGains, design_observer
from ..errors import DesignError, InputError
from ..estimation import SlidingModeObserver
from .flag import flag_record
from .isolation import ContactIsolator, isolate_intervals
from .params import ProtectionParams

__all__ = ["LogEstimate", "estimate_log", "motion_acceleration"]


@dataclass
class LogEstimate:
    """What :func:`estimate_log` returns: the estimate at every sample of the log.

    Attributes:
        t: Sample times, s (m,).
        q: Logged positions (m, n); v: logged velocities or ``None``; tau: logged torques (m, n).
        q_hat, v_hat, tau_d_hat: The observer's q̂, q̂̇ and τ̂_d (eq. 18) (m, n).
        flags: The strong-disturbance flags (m, n), bool.
        piece: Index of the log piece each sample belongs to (m,).
        joint_names: The robot's joints.
        gains: The observer gains used.
        protection: The thresholds' parameters.
        dt: The sample period, s.
        notes: What was done to the log (resampling, gaps, conversions).
        threshold, centre: The flag's threshold τ_s(t) and band centre b(t) at every sample (m, n): constant
            τ_s and 0 but for dynamic thresholds; ``None`` if not recorded.
        contacts: Per flagged interval (any joint), the contact isolated from τ̂_d (start, end, start_rel, end_rel
            and :meth:`nsmo.detect.isolation.ContactEstimate.as_dict`), or ``None`` if not asked for.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray | None
    tau: np.ndarray
    q_hat: np.ndarray
    v_hat: np.ndarray
    tau_d_hat: np.ndarray
    flags: np.ndarray
    piece: np.ndarray
    joint_names: tuple
    gains: ObserverGains
    protection: ProtectionParams
    dt: float
    notes: list = field(default_factory=list)
    threshold: np.ndarray | None = None
    centre: np.ndarray | None = None
    contacts: list | None = None

    def flagged_intervals(self) -> list[dict]:
        """Every interval during which a joint was flagged: joint, start, end (s, the log's stamps), the same from
        the log's first sample (``start_rel``, ``end_rel``: a bag's stamps are epoch seconds), peak |τ̂_d|."""
        out, t0 = [], float(self.t[0])
        for j, name in enumerate(self.joint_names):
            for a, b in intervals(self.flags[:, j]):
                start, end = float(self.t[a]), float(self.t[b - 1])
                out.append({"joint": name, "start": start, "end": end, "start_rel": start - t0,
                            "end_rel": end - t0, "peak_tau_d_hat": float(np.abs(self.tau_d_hat[a:b, j]).max())})
        return sorted(out, key=lambda r: (r["start"], r["joint"]))

    def summary(self) -> dict:
        """The figures of ``summary.json``: rate, duration, per-joint τ̂_d statistics, flagged intervals, gains."""
        d = self.tau_d_hat
        return {
            "rate_hz": 1.0 / self.dt,
            "duration_s": float(self.t[-1] - self.t[0]),
            "samples": int(self.t.shape[0]),
            "pieces": int(self.piece.max()) + 1,
            "joints": list(self.joint_names),
            "tau_d_hat": {"mean": d.mean(axis=0).tolist(), "std": d.std(axis=0).tolist(),
                          "max_abs": np.abs(d).max(axis=0).tolist()},
            "tau_s": self.protection.tau_s.tolist(),
            **({k: [None if not np.isfinite(x) else float(x) for x in getattr(self.protection, k)]
                for k in ("c_v", "c_a", "c_u", "tau_cap", "b_0", "b_c", "b_v", "b_lag")}
               if self.protection.dynamic else {}),
            "flagged_s": float(self.flags.any(axis=1).sum() * self.dt),
            "flagged_s_per_joint": (self.flags.sum(axis=0) * self.dt).tolist(),
            "flagged_intervals": self.flagged_intervals(),
            **({"contacts": self.contacts} if self.contacts is not None else {}),
            "observer": {"name": self.gains.name, "bandwidth_rad_s": self.gains.bandwidth, "bandwidth_note": self.gains.note,
                         "gains": self.gains.to_dict()},
            "notes": list(self.notes),
        }


def motion_acceleration(q: np.ndarray, dt: float) -> np.ndarray:
    """q̈ of a logged motion: second central difference after a zero-phase Butterworth (4th order, 20 Hz or a
    tenth of the rate); what stands in for q̈_d offline (:func:`estimate_log`, ``nsmo calibrate``)."""
    fs = 1.0 / dt
    if len(q) <= 30:
        return np.gradient(np.gradient(q, dt, axis=0), dt, axis=0)
    qf = lowpass(q, fs, default_cutoff(fs))
    return np.gradient(np.gradient(qf, dt, axis=0), dt, axis=0)


#: A joint flagged for more than this share of a log is flagged by the model's error, not by contacts.
FLAGGED_MOST = 0.5


def _model_notes(robot, tau_d_hat: np.ndarray, flags: np.ndarray, pp: ProtectionParams) -> list[str]:
    """What to do when a joint is flagged most of the time: its τ̂_d is the model's error (a mean far from zero, or a
    band the thresholds do not cover), which identification and calibration remove."""
    notes = []
    for j, name in enumerate(robot.joint_names):
        share = float(flags[:, j].mean()) if flags.shape[0] else 0.0
        if share > FLAGGED_MOST:
            notes.append(f"joint {name} is flagged {share:.0%} of the log (tau_d_hat mean {tau_d_hat[:, j].mean():+.3g}, "
                         f"std {tau_d_hat[:, j].std():.3g} {robot.units[j]['tau']}, against tau_s {pp.tau_s[j]:.3g}): that "
                         "is the model's error, not contacts; identify the arm on an excitation (nsmo identify) and "
                         "calibrate the thresholds on contact-free logs (nsmo calibrate)")
    return notes


def _startup_notes(robot, flags, piece, gains, dt: float) -> list[str]:
    """Say so when a piece's first flag rises within the observer's start-up: it starts at rest with f̂_d = 0
    wherever the arm is, so a log that begins mid-motion reads that motion as a disturbance until it catches up."""
    w = gains.bandwidth if np.isfinite(gains.bandwidth) and gains.bandwidth > 0 else 110.0
    window = max(int(round(10.0 / w / dt)), 1)          # about 10 / ω: the triple pole's step response settled
    out = []
    for ip in np.unique(piece):
        rows = np.flatnonzero(piece == ip)[:window]
        hit = [name for j, name in enumerate(robot.joint_names) if flags[rows, j].any()]
        if hit:
            out.append(f"piece {ip + 1}: flags on {hit} within its first {window * dt:.3g} s are the observer's "
                       "start-up (it starts at rest with f_d = 0 wherever the arm is: a log that begins mid-motion "
                       "reads the motion as a disturbance until the estimate catches up); cut the log's first "
                       "moments, or start it at rest")
    return out


def estimate_log(robot, logs, *, gains: ObserverGains | None = None, protection: ProtectionParams | None = None,
                 bandwidth: float | None = None, encoder_resolution: float | None = None,
                 contact: str | None = None, surface=None) -> LogEstimate:
    """Run the sliding mode observer and the flags over a recorded log.

    Args:
        robot: The :class:`nsmo.Robot` (the model the observer uses).
        logs: A :class:`nsmo.io.JointLog` fitted to the robot and uniform in time
            (:func:`nsmo.io.prepare_log`), or a list of such pieces at one rate.
        gains: Observer gains (e.g. a run's ``gains.json``); default
            ``design_observer(robot, dt, bandwidth=..., encoder_resolution=...)`` at the log's rate.
        protection: Thresholds and flag settings; default ``ProtectionParams(n=robot.n, strategy=0)``.
        contact: Isolate each flagged interval's contact (:mod:`nsmo.detect.isolation`, on the URDF's collision
            geometry or capsules: :func:`~nsmo.detect.isolation.default_surface`) as a ``"push"`` or a ``"pull"``
            (the first :data:`MAX_CONTACTS` intervals); ``None`` (default): not (``nsmo estimate`` does, as a push).
        surface: The :class:`nsmo.model.surface.ContactSurface` to isolate on, default
            :func:`~nsmo.detect.isolation.default_surface`.

    Raises:
        InputError: A log whose joints are not the robot's, logs of different rates, or not uniform.
    """
    pieces = list(logs) if isinstance(logs, (list, tuple)) else [logs]
    n = robot.n
    for p in pieces:
        if tuple(p.joint_names) != tuple(robot.joint_names) or p.tau is None:
            raise InputError("log", f"{p.source}: not fitted to robot '{robot.name}' (use nsmo.io.prepare_log or "
                                    "JointLog.for_robot)")
        if not p.uniform:
            raise InputError("log", f"{p.source}: time stamps are not uniform (use JointLog.resample)")
    dt = pieces[0].period
    if any(abs(p.period - dt) > 1e-6 * dt for p in pieces):
        raise InputError("log", f"pieces have different periods {[p.period for p in pieces]}")
    if gains is None:
        gains = design_observer(robot, dt, bandwidth=bandwidth, encoder_resolution=encoder_resolution)
    elif np.isfinite(gains.bandwidth) and gains.bandwidth * dt > RATE_LIMIT:     # as ControlCycle refuses them
        raise DesignError(f"observer gains '{gains.name}' (bandwidth {gains.bandwidth:g} rad/s) need a period of at "
                          f"most {RATE_LIMIT / gains.bandwidth:.4g} s, not the log's {dt:.4g} s ({1 / dt:.4g} Hz): "
                          "give no --gains (designed for the log's rate) or gains designed for it")
    pp = ProtectionParams(n=n, strategy=0) if protection is None else protection
    obs = SlidingModeObserver(robot, gains, dt)
    est = obs.estimate
    m = sum(len(p) for p in pieces)
    out = {k: np.empty((m, n)) for k in ("q_hat", "v_hat", "tau_d_hat")}
    flags = np.zeros((m, n), dtype=bool)
    threshold, centre = np.empty((m, n)), np.empty((m, n))
    piece = np.empty(m, dtype=np.int64)
    k0 = 0
    for ip, p in enumerate(pieces):
        q, tau = np.ascontiguousarray(p.q), np.ascontiguousarray(p.tau)
        rows = slice(k0, k0 + len(p))
        obs.reset(q[0])
        for k in range(len(p)):
            if k:
                obs.advance(q[k], tau[k - 1])     # the torque that acted over the period that just ended
            i = k0 + k
            out["q_hat"][i], out["v_hat"][i], out["tau_d_hat"][i] = est.q, est.v, est.tau_d
        flag = pp.flag(dt)
        acc = motion_acceleration(q, dt) if flag.dynamic or flag.change else np.zeros_like(q)
        u_last = np.vstack([np.zeros((1, n)), tau[:-1]])
        flags[rows], threshold[rows], centre[rows], _ = flag_record(flag, out["tau_d_hat"][rows], out["v_hat"][rows],
                                                                    acc, u_last)
        piece[rows] = ip
        k0 += len(p)

    def cat(name):
        return None if getattr(pieces[0], name) is None else np.concatenate([getattr(p, name) for p in pieces])

    notes = [note for p in pieces for note in p.notes] + _model_notes(robot, out["tau_d_hat"], flags, pp)
    notes += _startup_notes(robot, flags, piece, gains, dt)
    t, q = cat("t"), cat("q")
    contacts = None
    if contact is not None:
        contacts = _contacts(ContactIsolator(robot, pp.tau_s, surface, contact=contact), t, q, out["tau_d_hat"], flags,
                             piece)
        if len(contacts) == MAX_CONTACTS:
            notes.append(f"contacts isolated for the first {MAX_CONTACTS} flagged intervals only")
    return LogEstimate(t=t, q=q, v=cat("v"), tau=cat("tau"), flags=flags, piece=piece,
                       joint_names=tuple(robot.joint_names), gains=gains, protection=pp, dt=dt,
                       notes=list(dict.fromkeys(notes)), threshold=threshold, centre=centre, contacts=contacts, **out)


#: ``estimate_log`` isolates the contacts of at most this many flagged intervals (a log its thresholds flag all the
#: time has thousands, which say nothing of contacts).
MAX_CONTACTS = 500


def _contacts(iso: ContactIsolator, t, q, tau_d_hat, flags, piece) -> list[dict]:
    """Every flagged interval's isolated contact (any joint flagged; within one piece), with its times."""
    out = []
    for ip in range(int(piece.max()) + 1):
        rows = np.flatnonzero(piece == ip)
        for a, b, e in isolate_intervals(iso, q[rows], tau_d_hat[rows], flags[rows], limit=MAX_CONTACTS - len(out)):
            a, b = rows[a], rows[b - 1]
            out.append({"start": float(t[a]), "end": float(t[b]), "start_rel": float(t[a] - t[0]),
                        "end_rel": float(t[b] - t[0]), **e.as_dict()})
    return out
