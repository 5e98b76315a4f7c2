r"""Thresholds sized from data: what the observer reads on contact-free motion, with a margin (``nsmo calibrate``).

Even an identified model leaves a residual that grows with speed and acceleration; hand-set
constants either flag fast motions or miss light touches. From contact-free logs, with the
observer run offline (:func:`nsmo.detect.offline.estimate_log`):

* **static**: :math:`\tau_{s,i} = m \cdot Q_p(|\hat\tau_{d,i}|)`, a high quantile p (default
  0.999) of the reconstructed disturbance times a safety margin m (default 1.5);
* **dynamic** (Fig. 5 with a moving threshold, as :class:`~nsmo.detect.flag.DisturbanceFlag`):
  a band :math:`|\hat\tau_{d,i} - b_i(t)| \le \tau_{s,i}(t)` with half-width
  :math:`\tau_{s,i}(t) = \tau_{0,i} + c_{v,i}|\dot{\hat q}_i| + c_{a,i}|\ddot q_i| + c_{u,i}|u_i|` and centre
  :math:`b_i(t) = b_{0,i} + b_{c,i}\tanh(\dot{\hat q}_i/v_b) + b_{v,i}\,\mathrm{sat}(\dot{\hat q}_i, v_{max,i})`
  (:math:`v_{max,i}` the largest speed in the logs: the centre does not extrapolate) through three
  first-order lags :math:`T_b` (τ̂_d follows a friction that flips with the direction of motion only with the
  observer's lag, a triple pole at −ω for the recommended design; :math:`T_b` is the one of
  :data:`LAG_RATIOS` / ω that gives the narrowest bands): the narrowest band that
  covers every sample with the margin, by one linear program per joint (``scipy.optimize.linprog``),
  with :math:`x_k = [1, |\dot{\hat q}_k|, |\ddot q_k|, |u_k|]`, :math:`z_k = [1, \tanh(\dot{\hat q}_k/v_b),
  \dot{\hat q}_k]`, θ = (τ_0, c_v, c_a, c_u) and β = (b_0, b_c, b_v):

  .. math::

      \min_{\theta \ge 0,\ \beta}\ \frac1K\sum_k \theta^T x_k
      \quad\text{s.t.}\quad \theta^T x_k \ge m\,|\hat\tau_{d,k} - \beta^T z_k|\ \ \forall k,
      \qquad \tau_0 \ge m\,\tau_{rest},

  (each absolute value two linear constraints), with :math:`\tau_{rest}` the median of
  :math:`|\hat\tau_d - b|` over the slowest tenth of the samples (b from a first fit without it):
  a floor that keeps τ_0 above the observer's noise at rest in states the logs did not visit; and a ceiling
  :math:`\tau_{cap,i} = \max(\tau_{s,i}, \tau_{0,i})`, the static threshold, so that the half-width
  does not grow without bound in states faster than the logs'.

  By default the band is about zero (β = 0: the plain form τ_0 + c_v|q̂̇| + c_a|q̈| + c_u|u|).
  ``centre=True`` fits the centre too: what an identified model still gets wrong
  *systematically* on the task's motion, an offset and a friction (Coulomb-like and viscous)
  that differs from the identification's, e.g. friction that grows with the load when the task
  loads a joint more than the excitation did. It holds only for motions like the
  calibration's: on ``ur5-model-error`` it detects touches 48–85 % lighter than the static
  thresholds on five of the six joints, with 0 s of false alarms on a held-out motion no faster
  than the calibration's and 0.07 s in 12 s on one 1.3 times faster (``benchmarks/bringup.py``),
  where the band about zero has none. Only
  terms in the joint's own velocity enter the centre: with q̈ and u as well it would fit the
  calibration motion's gravity and inertia errors too, which do not carry over to another motion.

A contact in a "contact-free" log would inflate every threshold (a 3 N m, 200 ms pulse raised
one 600-fold): a time span where |τ̂_d| stands above 20 times the joint's median (a statistic
a contact as long as half the logs does not move) is refused as a contact, with its start, end
and peak; ``allow_outliers`` (``--allow-contacts``) fits anyway and notes it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import CalibrationError, InputError
from .flag import flag_record, lag_factor
from .offline import motion_acceleration
from .params import ProtectionParams

__all__ = ["CHANGE_FLOOR", "Calibration", "MIN_DURATION", "calibrate", "change_deviation", "false_alarm_seconds"]

#: Seconds of contact-free data calibration needs at least.
MIN_DURATION = 5.0
#: The lags of the band's centre calibration tries, in units of 1/ω (ω the observer's bandwidth; 110 rad/s if the
#: gains do not say).
LAG_RATIOS = (0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0)
#: A sample above this many times the joint's median |τ̂_d| is a clear outlier (a contact). The median, not a high
#: quantile: a contact as long as half the logs leaves it where the contact-free motion puts it (the 99th percentile
#: moves once a contact lasts 1 % of the logs, and then hides it). Measured on the bundled scenarios' contact-free
#: motion, the largest |τ̂_d| is 1.2–13 times the median (paper arm 6.8–10, Panda 5.8–13, UR5 1.2–3.8); with the
#: paper arm's and the Panda's ropes and balls 16–680 times (``python benchmarks/calibration_contacts.py``; on
#: ``ur5-model-error`` with the URDF as the model, its model error hides the events at every threshold).
OUTLIER_RATIO = 20.0
#: |τ̂_d| quantiles below this (N m) are no signal at all: a still arm logged without noise.
MIN_SIGNAL = 1e-9
#: The change detector's threshold is at least this share of the band's, τ_c ≥ CHANGE_FLOOR · τ_s (not in the paper).
#: Chosen on ``ur5-hold-push`` (``python benchmarks/hold_push.py``, docs/bringup.md), a held UR5 whose joints stick,
#: so that the change detector adds no false alarm to the band's over 30 held-out minutes: calibrated on 180 s, the
#: quantile alone put τ_c on two wrist joints at a sixth of τ_s or less, and the arm, nothing touching it, rose above
#: it for 34 s in those 30 (69 s on an Intel Xeon); a floor of a quarter still left 24 s (14 s). At rest a push on
#: that arm changes the encoders at all only from about half the band's (a stuck joint's friction takes the rest).
CHANGE_FLOOR = 0.5


def _contacts(tau, t, names, allow: bool, also=()) -> list[str]:
    """Refuse (or, with ``allow``, note) the time spans where a joint's |τ̂_d| stands above :data:`OUTLIER_RATIO`
    times its median, naming the largest span's start, end and peak, and the joint (and ``also``: why the logs may
    disagree)."""
    from .._signal import intervals

    q50 = np.median(tau, axis=0)
    notes = []
    for i, name in enumerate(names):
        spans = intervals(tau[:, i] > OUTLIER_RATIO * max(q50[i], 1e-12))
        if not spans:
            continue
        a, b = max(spans, key=lambda ab: tau[ab[0]:ab[1], i].max())
        peak = float(tau[a:b, i].max())
        msg = (f"joint {name} from t = {t[a]:.3f} to {t[b - 1]:.3f} s ({len(spans)} span(s) in all): |tau_d_hat| "
               f"up to {peak:.4g}, {peak / q50[i]:.3g} times its median ({q50[i]:.4g}): a contact in a "
               "contact-free log?")
        if not allow:
            raise CalibrationError(msg + " Cut it out of the log, or pass --allow-contacts" +
                                   "".join(f" (and: {x})" for x in also), joint=name, time=float(t[a]))
        notes.append("contact kept: " + msg)
    return notes


#: Logs whose median |τ̂_d| differ by more than this factor on a joint are not alike (another arm, payload or model).
UNLIKE_LOGS = 5.0


def _unlike_logs(estimates, skip: float) -> list[str]:
    """A note when the logs' median |τ̂_d| differ by more than :data:`UNLIKE_LOGS` times on a joint: logs of
    different arms (or payloads) with the same joint names, fitted together, give thresholds that suit neither."""
    if len(estimates) < 2:
        return []
    med = np.array([np.median(np.abs(e.tau_d_hat[(e.t - e.t[0]) >= skip]), axis=0) for e in estimates])
    lo, hi = med.min(axis=0), med.max(axis=0)
    ratio = hi / np.maximum(lo, 1e-12)
    j = int(np.argmax(ratio))
    if ratio[j] <= UNLIKE_LOGS:
        return []
    a, b = int(np.argmin(med[:, j])), int(np.argmax(med[:, j]))
    return [f"the logs are not alike on joint {estimates[0].joint_names[j]}: median |tau_d_hat| {med[b, j]:.3g} in "
            f"log {b + 1} against {med[a, j]:.3g} in log {a + 1} ({ratio[j]:.3g} times): logs of different arms, "
            "payloads or models? Thresholds fitted to both suit neither"]


def _check_signal(tau, names) -> None:
    """Refuse logs in which a joint's τ̂_d is zero throughout (no motion, no noise): no threshold can be sized."""
    still = [name for i, name in enumerate(names) if np.quantile(tau[:, i], 0.999) < MIN_SIGNAL]
    if still:
        raise CalibrationError(f"joint(s) {still}: |tau_d_hat| stays below {MIN_SIGNAL:g} N m throughout the logs "
                               "(an arm that did not move, logged without noise): thresholds sized on that would "
                               "flag any real motion; calibrate on logs of the task's motion", joint=still[0])


@dataclass
class Calibration:
    """Static and dynamic thresholds fitted by :func:`calibrate`, and the figures behind them.

    Attributes:
        tau_s: The static thresholds (n,).
        tau_0, c_v, c_a, c_u: The dynamic thresholds' coefficients (n,); their ceiling is :attr:`tau_cap`.
        b_0, b_c, b_v, b_velocity: The centre of their band (zero but with ``centre=True``).
        b_vmax: The largest |q̂̇| per joint in the data: the centre's viscous term stops growing there.
        b_lag: The time constant of the centre's lags per joint, s (of :data:`LAG_RATIOS` / ω, the one that gives
            the narrowest band).
        quantile, margin: p and m of the module docstring.
        typical_speed, typical_acceleration, typical_torque: Medians of |q̂̇|, |q̈| and |u| over the data.
        peak: max |τ̂_d| per joint over the data.
        duration: Seconds of data.
        notes: What was found.
        tau_c, baseline_time: With ``change=True``: the change detector's thresholds (n,) and its baseline's time
            constant T_β, s (``None`` and 1 s otherwise); the tables then carry them.
    """

    tau_s: np.ndarray
    tau_0: np.ndarray
    c_v: np.ndarray
    c_a: np.ndarray
    c_u: np.ndarray
    b_0: np.ndarray
    b_c: np.ndarray
    b_v: np.ndarray
    b_velocity: float
    b_vmax: np.ndarray
    b_lag: np.ndarray
    quantile: float
    margin: float
    typical_speed: np.ndarray
    typical_acceleration: np.ndarray
    typical_torque: np.ndarray
    peak: np.ndarray
    duration: float
    notes: list = field(default_factory=list)
    tau_c: np.ndarray | None = None
    baseline_time: float = 1.0

    @property
    def tau_cap(self) -> np.ndarray:
        """The dynamic thresholds' ceiling: the static thresholds (or τ_0 where that is higher)."""
        return np.maximum(self.tau_s, self.tau_0)

    def table(self, dynamic: bool = True) -> dict:
        """The ``[protection]`` table of these thresholds (what ``nsmo calibrate`` writes), with the change
        detector's where it was fitted."""
        change = ({"tau_c": self.tau_c.tolist(), "baseline_time": self.baseline_time} if self.tau_c is not None
                  else {})
        if dynamic:
            centre = ({"b_0": self.b_0.tolist(), "b_c": self.b_c.tolist(), "b_v": self.b_v.tolist(),
                       "b_velocity": self.b_velocity, "b_vmax": self.b_vmax.tolist(), "b_lag": self.b_lag.tolist()}
                      if self.b_0.any() or self.b_c.any() or self.b_v.any() else {})
            return {"tau_s": self.tau_0.tolist(), "c_v": self.c_v.tolist(), "c_a": self.c_a.tolist(),
                    "c_u": self.c_u.tolist(), "tau_cap": self.tau_cap.tolist(), **centre, **change}
        return {"tau_s": self.tau_s.tolist(), **change}

    def params(self, n: int, dynamic: bool = True, **kw) -> ProtectionParams:
        """:class:`ProtectionParams` with these thresholds (``kw``: the other settings)."""
        return ProtectionParams(n=n, **self.table(dynamic), **kw)

    def detectable(self) -> dict:
        """The smallest disturbance torque each set detects, per joint: at rest and at the data's typical motion."""
        at_typ = np.minimum(self.tau_0 + self.c_v * self.typical_speed + self.c_a * self.typical_acceleration
                            + self.c_u * self.typical_torque, self.tau_cap)
        return {"static": self.tau_s.tolist(), "dynamic_at_rest": self.tau_0.tolist(),
                "dynamic_at_typical_motion": at_typ.tolist()}


def _signals(estimates, skip: float):
    """τ̂_d, q̂̇ (signed), |q̈|, |u| (the torque of the last period) and t of every sample, the first ``skip``
    seconds of each piece left out."""
    keep = [(e.t - e.t[0]) >= skip for e in estimates]

    def cat(f):
        return np.concatenate([f(e)[k] for e, k in zip(estimates, keep)])

    u_last = cat(lambda e: np.vstack([np.zeros((1, e.tau.shape[1])), e.tau[:-1]]))
    return (cat(lambda e: e.tau_d_hat), cat(lambda e: e.v_hat), np.abs(cat(lambda e: motion_acceleration(e.q, e.dt))),
            np.abs(u_last), cat(lambda e: e.t))


def _centre_features(estimates, skip: float, b_velocity: float, vmax: np.ndarray, lag: np.ndarray) -> np.ndarray:
    """z = [1, tanh(q̂̇/v_b), sat(q̂̇, v_max)] through the lags, as the flag computes the centre (from a zero state at
    each log's start), the first ``skip`` seconds left out: (3, samples, n)."""
    from scipy.signal import lfilter

    out = []
    for e in estimates:
        v = e.v_hat
        z = np.stack([np.ones_like(v), np.tanh(v / b_velocity), np.clip(v, -vmax, vmax)])
        for i, T in enumerate(lag):
            alpha = lag_factor(T, e.dt)
            for _ in range(3 if alpha < 1.0 else 0):            # three first-order lags, as the flag's kernel
                z[:, :, i] = lfilter([alpha], [1.0, alpha - 1.0], z[:, :, i], axis=1)
        out.append(z[:, (e.t - e.t[0]) >= skip])
    return np.concatenate(out, axis=1)


def change_deviation(estimate, params: ProtectionParams, acc: np.ndarray) -> np.ndarray:
    """What the change detector of ``params`` compares with τ_c at each sample of a (contact-free) log's estimate,
    |τ̂_d − b| − β floored at 0, and −1 where it is not armed (m, n): the flag's own loop
    (:func:`~nsmo.detect.flag.flag_record`) with both thresholds out of reach, so that no flag freezes its baseline;
    ``acc`` the reference acceleration per sample, for the arming (offline, the logged motion's,
    :func:`~nsmo.detect.offline.motion_acceleration`)."""
    probe = ProtectionParams(n=params.n, strategy=0, tau_s=np.full(params.n, 1e300),
                             tau_c=np.full(params.n, 1e300), baseline_time=params.baseline_time,
                             baseline_hold=params.baseline_hold, rest_speed=params.rest_speed,
                             rest_accel=params.rest_accel, rest_time=params.rest_time)
    z = np.zeros_like(estimate.tau_d_hat)
    return flag_record(probe.flag(estimate.dt), estimate.tau_d_hat, estimate.v_hat, acc, z).deviation


def _change_thresholds(estimates, tau_s, accelerations, *, skip, quantile, margin, baseline_time, floor, names,
                       notes) -> np.ndarray:
    """τ_c of :func:`calibrate` (``change=True``): m · Q_p of the change detector's gain where it is armed, at least
    ``floor`` · τ_s (a note names the joints where the floor binds)."""
    probe = ProtectionParams(n=len(tau_s), strategy=0, tau_s=tau_s, tau_c=1.0, baseline_time=baseline_time)
    accs = accelerations or [motion_acceleration(e.q, e.dt) for e in estimates]
    dev = np.concatenate([change_deviation(e, probe, acc)[(e.t - e.t[0]) >= skip] for e, acc in zip(estimates, accs)])
    armed = (dev >= 0).all(axis=1)                 # −1: the detector was not armed (in motion)
    if not armed.any():
        raise CalibrationError("the change detector arms on an arm at rest (every joint slower than "
                               f"{probe.rest_speed:g} rad/s for {probe.rest_time:g} s); the logs never rest")
    tau_c = margin * np.maximum(np.quantile(dev[armed], quantile, axis=0), MIN_SIGNAL)
    floored = tau_c < floor * tau_s
    if floored.any():
        notes.append(f"τ_c is its floor, {floor:g} τ_s, on " + ", ".join(f"'{names[i]}'" for i in np.flatnonzero(floored))
                     + " (the logs' changes at rest stay under it)")
    return np.maximum(tau_c, floor * tau_s)


def calibrate(estimates, *, quantile: float = 0.999, margin: float = 1.5, max_samples: int = 20000,
              allow_outliers: bool = False, skip: float = 1.0, centre: bool = False,
              b_velocity: float = 0.01, change: bool = False, baseline_time: float = 1.0,
              accelerations=None, change_floor: float = CHANGE_FLOOR) -> Calibration:
    """Fit static and dynamic thresholds to the observer's output on contact-free logs.

    Args:
        estimates: :class:`~nsmo.detect.offline.LogEstimate` of each contact-free log (one robot).
        quantile: p of the static thresholds.
        margin: m ≥ 1.
        max_samples: The LP uses at most this many samples (evenly spread).
        allow_outliers: Fit even where a joint's |τ̂_d| looks like a contact (else :class:`CalibrationError`).
        skip: Seconds left out at the start of each log: the observer's start-up (it starts at rest
            with f̂_d = 0 wherever the arm is), as the metrics' warm-up.
        centre: Fit the band's centre b(t) too (for motions no faster than the logs'); default: a band about zero.
        b_velocity: v_b of the centre's tanh term, rad/s (the robot model's Coulomb smoothing, 0.01 by default).
        change: Fit the change detector too (:mod:`nsmo.detect.flag`): τ_c,i = m · Q_p(|τ̂_d,i| − β_i) over the
            samples where it is armed (the arm at rest), β the baseline of time constant ``baseline_time`` (s), and
            at least ``change_floor`` · τ_s,i (:data:`CHANGE_FLOOR`: a quantile over minutes of holding does not
            bound the slips of hours).
        accelerations: The reference acceleration q̈_d per sample of each log, for the change detector's arming
            (default the logged motion's: a stuck joint whose reference has begun to move shows none).

    Raises:
        CalibrationError: Less than :data:`MIN_DURATION` s of data, a time span that looks like a contact, or a
            joint whose τ̂_d is zero throughout.
    """
    from scipy.optimize import linprog

    estimates = list(estimates) if isinstance(estimates, (list, tuple)) else [estimates]
    if not 0.5 <= quantile < 1 or not margin >= 1:
        raise InputError("calibrate", f"quantile {quantile!r} in [0.5, 1) and margin {margin!r} >= 1 expected")
    if not (isinstance(change_floor, (int, float)) and 0 <= change_floor <= 1):
        raise InputError("calibrate", f"change_floor {change_floor!r}: expected a share of τ_s in [0, 1]")
    if not (isinstance(b_velocity, (int, float)) and np.isfinite(b_velocity) and b_velocity > 0):
        raise InputError("calibrate", f"b_velocity {b_velocity!r}: expected a positive velocity in rad/s")
    duration = sum(max(float(e.t.shape[0] * e.dt) - skip, 0.0) for e in estimates)
    if duration < MIN_DURATION:
        raise CalibrationError(f"calibration needs at least {MIN_DURATION:g} s of contact-free motion after the "
                               f"first {skip:g} s of each log; the logs have {duration:.3g} s")
    signed_tau, v, a, u, t = _signals(estimates, skip)
    tau, v = np.abs(signed_tau), np.abs(v)
    names = estimates[0].joint_names
    n = tau.shape[1]
    notes = []
    unlike = _unlike_logs(estimates, skip)
    notes += unlike + _contacts(tau, t, names, allow_outliers, also=unlike)
    _check_signal(tau, names)
    tau_s = margin * np.quantile(tau, quantile, axis=0)
    step = max(1, tau.shape[0] // max_samples)
    T, V, A, U, ST = tau[::step], v[::step], a[::step], u[::step], signed_tau[::step]
    slow = v <= np.quantile(v, 0.1, axis=0)
    vmax = np.maximum(v.max(axis=0), 1e-9)
    nb = 3 if centre else 0

    def solve(i, floor, Z):
        # variables (τ0, c_v, c_a, c_u, b_0, b_c, b_v); cost: the mean half-width θᵀx;
        # ±m (τ̂ − βᵀz) − θᵀx ≤ 0, i.e. −θᵀx ∓ m βᵀz ≤ ∓ m τ̂ (the signed residual, not |τ̂|)
        X = np.column_stack([np.ones(len(T)), V[:, i], A[:, i], U[:, i]])
        if centre:
            Zi = Z[:, :, i].T
            A_ub = np.vstack([np.hstack([-X, -margin * Zi]), np.hstack([-X, margin * Zi])])
            b_ub = np.concatenate([-margin * ST[:, i], margin * ST[:, i]])
        else:
            A_ub, b_ub = -X, -margin * T[:, i]
        res = linprog(c=np.concatenate([X.mean(axis=0), np.zeros(nb)]), A_ub=A_ub, b_ub=b_ub,
                      bounds=[(floor, None)] + [(0, None)] * 3 + [(None, None)] * nb, method="highs")
        if res.status != 0:
            raise CalibrationError(f"the threshold LP for joint {names[i]} failed: {res.message}")
        return res.x, res.fun

    lag, first = np.zeros(n), None
    if centre:
        # The centre's lag, per joint: the candidate whose band (fitted without the floor) is narrowest.
        w = getattr(estimates[0].gains, "bandwidth", np.nan)
        w = w if np.isfinite(w) and w > 0 else 110.0
        best = np.full(n, np.inf)
        first = [None] * n
        for cand in (r / w for r in LAG_RATIOS):
            Z = _centre_features(estimates, skip, b_velocity, vmax, np.full(n, cand))[:, ::step]
            for i in range(n):
                fit = solve(i, 0.0, Z)
                if not np.isfinite(best[i]) or fit[1] < best[i] - 1e-9 * abs(best[i]):
                    best[i], lag[i], first[i] = fit[1], cand, fit
        Z_all = _centre_features(estimates, skip, b_velocity, vmax, lag)
        Z = Z_all[:, ::step]
    coef, fitted = np.empty((4, n)), np.zeros((3, n))
    for i in range(n):
        # The floor of τ_0: m × the median distance from the band's centre over the slowest samples (for a
        # centred band, the centre of the first fit, without the floor).
        resid = signed_tau[:, i] if not centre else signed_tau[:, i] - Z_all[:, :, i].T @ first[i][0][4:]
        x, _ = solve(i, margin * float(np.median(np.abs(resid[slow[:, i]]))), Z if centre else None)
        coef[:, i] = x[:4]
        if centre:
            fitted[:, i] = x[4:]
    tau_0, c_v, c_a, c_u = coef
    tau_c = None
    if change:
        tau_c = _change_thresholds(estimates, tau_s, accelerations, skip=skip, quantile=quantile, margin=margin,
                                   baseline_time=baseline_time, floor=change_floor, names=names, notes=notes)
    return Calibration(tau_s, tau_0, c_v, c_a, c_u, *fitted, b_velocity, vmax, lag, quantile, margin,
                       np.median(v, axis=0), np.median(a, axis=0), np.median(u, axis=0), tau.max(axis=0), duration,
                       notes, tau_c, float(baseline_time))


def false_alarm_seconds(robot, estimate, params: ProtectionParams, skip: float = 1.0) -> float:
    """Seconds flagged by ``params`` over a (contact-free) log's estimate, replayed through the flag
    (:func:`~nsmo.detect.flag.flag_record`, as :func:`~nsmo.detect.offline.estimate_log` runs it), after the
    first ``skip`` seconds (the observer's start-up)."""
    flag = params.flag(estimate.dt)
    acc = motion_acceleration(estimate.q, estimate.dt) if flag.dynamic or flag.change else np.zeros_like(estimate.q)
    u_last = np.vstack([np.zeros((1, robot.n)), estimate.tau[:-1]])
    rec = flag_record(flag, estimate.tau_d_hat, estimate.v_hat, acc, u_last)
    late = estimate.t - estimate.t[0] >= skip
    return int(np.count_nonzero(rec.flags.any(axis=1) & late)) * estimate.dt
