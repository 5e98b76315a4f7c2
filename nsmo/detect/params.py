r"""The ``[protection]`` table: the thresholds of the flag and the settings of the reaction, validated in one place.

:class:`ProtectionParams` is the one record of everything a ``[protection]`` table may hold: the flag's
thresholds (Fig. 5, static or dynamic, eq. 39's τ_s) read by :class:`nsmo.detect.flag.DisturbanceFlag`,
and the reaction's settings (Strategies 1 and 2, eqs. 35–39, Table I) read by
:class:`nsmo.control.reaction.Protection`. It sits in ``detect/`` because the flag, which comes first in the
pipeline, reads it first.

Its constructor is the only validator: a scenario file, a thresholds file (:meth:`ProtectionParams.from_toml`),
the command line and a caller's keyword arguments all go through it, and the keys a table may hold are its
fields (:data:`PROTECTION_KEYS`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from .._checks import per_joint
from ..errors import ConfigError
from .flag import DisturbanceFlag

__all__ = ["PROTECTION_KEYS", "REACTIONS", "ProtectionParams"]

#: The paper's Section IV values for its 2-joint arm, and what other arms get.
_PAPER = {"tau_s": ([0.9, 1.9], 1.0), "delta": ([2.0, 4.0], 5.0), "k": ([2.0, 1.1], 1.0)}
#: The reactions beside the paper's Strategies 1 and 2 (:mod:`nsmo.control.safety`).
REACTIONS = ("stop0", "stop1", "stop2", "retract", "float", "admittance")
_STRATEGIES = (0, 1, 2) + REACTIONS
_BOUNDS = ("any", "flagged", "always")
_RESUME = ("auto", "acknowledge")


def _number(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def _vec(name, value, n, signed=False):
    """One number for every joint, or n numbers (finite; non-negative unless ``signed``)."""
    what = "" if signed else " non-negative"
    arr = per_joint(value, n)
    if arr is None or not np.isfinite(arr).all() or (not signed and np.any(arr < 0)):
        raise ConfigError("argument", name, value.tolist() if isinstance(value, np.ndarray) else value,
                          f"a{what} number or a list of {n}{what} numbers")
    return arr


def _scalar(name, value, expected, *, positive=False):
    if not _number(value) or not np.isfinite(value) or value < 0 or (positive and value <= 0):
        raise ConfigError("argument", name, value, expected)
    return float(value)


@dataclass
class ProtectionParams:
    """Parameters of the protective reaction (defaults: the paper's Section IV for 2 joints).

    Attributes:
        strategy: 0 (off: flags only), 1 (torque bounds, eqs. 35–36), 2 (trajectory
            change of eqs. 37–39 plus the bounds), or one of the reactions of :mod:`nsmo.control.safety` (not in
            the paper): ``"stop0"``, ``"stop1"``, ``"stop2"`` (IEC 60204-1 stop categories 0, 1, 2),
            ``"retract"``, ``"float"`` or ``"admittance"``.
        stop_decel: The controlled stops' deceleration per joint, rad/s² (stop1, stop2, and the stop of the
            motion the arm had that retract and admittance start with); default 40 (1 rad/s stops in 25 ms).
        retract_distance, retract_speed: How far retract moves the arm along the estimated disturbance (the
            Euclidean norm in joint space, rad; default 0.05) and at what top speed (rad/s; default 0.5, and no
            joint above its velocity limit).
        hold_poles: The controller's poles while stop2 stops and holds the arm, rad/s: two negative numbers for
            every joint, or a pair per joint (default: none, the controller's own). A held pose gives way to a load
            that keeps changing at about its rate over the position gain (the product of the poles); a stiffer hold
            gives way less and presses harder into a clamp (docs/reactions.md, "Stops on the UR5"); not in the
            paper. Other reactions ignore it.
        admittance_mass, admittance_damping: The virtual mass (kg m²) and damping (N m s/rad) per joint of
            admittance: M Δ̈ + D Δ̇ = τ_e, τ_e what stands of τ̂_d above τ_s, |Δ̇| at most ``retract_speed``
            (default 0.2 and 5: a 40 ms lag, 0.2 rad/s per N m above the threshold).
        resume: What a reaction does once the flag has fallen (and its motion is done): ``"auto"`` (return to the
            task, as Strategies 1 and 2 always do) or ``"acknowledge"`` (stay stopped, holding, until
            :meth:`nsmo.ControlCycle.acknowledge`). Default (``None``, :attr:`resume_mode`): ``"acknowledge"`` for
            the stops and retract (a stopped arm never resumes by itself), ``"auto"`` for float and admittance.
        tau_s: Thresholds τ_s,i of Fig. 5 / eq. (39), N m (τ_0,i of a dynamic threshold).
        c_v, c_a, c_u: Coefficients of the dynamic threshold τ_s,i(t) = min(τ_0,i + c_v,i |q̂̇_i|
            + c_a,i |q̈_d,i| + c_u,i |u_i|, τ_cap,i) (N m s/rad, N m s²/rad, per N m); default 0 (constant).
        tau_cap: The dynamic threshold's ceiling τ_cap,i ≥ τ_0,i, N m (default: none). ``nsmo calibrate``
            sets it to the larger of the static thresholds it fits on the same data and τ_0, so the dynamic
            threshold does not grow without bound in states faster than the logs'.
        b_0, b_c, b_v, b_velocity, b_vmax: The centre of a dynamic threshold's band, b_i(t) = b_0,i
            + b_c,i tanh(q̂̇_i / v_b) + b_v,i sat(q̂̇_i, v_max,i) (N m, N m, N m s/rad; v_b = ``b_velocity``,
            rad/s; v_max = ``b_vmax``, rad/s per joint, default none): the flag compares |τ̂_d,i − b_i(t)|
            with τ_s,i(t). Default 0 (the band is centred on zero). It is the offset and the friction an
            identified model still gets wrong on the task's motion (e.g. friction that grows with the
            load, as harmonic drives have), which ``nsmo calibrate --centre`` fits together with the
            thresholds; not in the paper. ``nsmo calibrate`` sets v_max to the largest speed in its
            logs, so the centre does not extrapolate beyond what it was fitted on. The reaction then
            acts on τ̂_d − b(t) too: Table I's signs, eq. (36)'s bounds and eq. (39)'s exponent.
        b_lag: The centre passes through three first-order lags of this time constant in a row, s per
            joint (default 0): τ̂_d follows a friction that flips with the direction of motion only with the
            observer's lag (a triple pole at −ω for the recommended design), and a centre that flips at
            once is off by the flip while τ̂_d catches up, the more so on faster reversals than the
            calibration's. ``nsmo calibrate --centre`` picks it with the band (0–4/ω).
        tau_c: The change detector's thresholds τ_c,i, N m (default: none, off): strong also when |τ̂_d,i − b_i|
            gains more than τ_c,i on its baseline β_i, a lag of it that follows slow changes (:mod:`nsmo.detect.flag`);
            not in the paper. ``nsmo calibrate --change`` fits it.
        baseline_time: The baseline's time constant T_β, s (default 1): what rises slower than this, it follows.
        baseline_hold: The longest the baseline stands frozen while a joint is flagged, s (default 1): then it
            learns the offset a push left (a joint held away against static friction).
        rest_speed, rest_accel, rest_time: The change detector watches an arm at rest: it arms once every |q̂̇_i|
            has stayed below ``rest_speed`` (rad/s, default 0.01) and every |q̈_d,i| below ``rest_accel`` (rad/s²,
            default 0.05) for ``rest_time`` (s, default 0.5); in motion the absolute band alone flags (static
            friction makes τ̂_d jump where a motion breaks away or stops).
        delta, k: δ_i and k_i of eq. (36).
        k_s: |k_s,i| of eq. (39) and Table I.
        delta_t: Δt of eq. (38), s: how far ahead the yielding reference is placed. The paper
            does not give it; 0.05 s (50 control periods) keeps the reference within a few
            degrees of the arm at the velocities of Section IV.
        debounce: Time |τ̂_d,i| must stay above τ_s,i before the flag rises, s (0: at once,
            as Fig. 5 does).
        hysteresis: The flag falls only when |τ̂_d,i| < (1 − hysteresis)·τ_s,i ...
        hold: ... and at least ``hold`` seconds after it rose (no chattering flag).
        bounds: When the bounds of eq. (36) act: ``"any"`` (on every joint while any joint
            is strong, since a contact loads several joints at once), ``"flagged"`` (only
            on strong joints), or ``"always"``. The paper does not say; default ``"any"``.
            ``"flagged"`` is unsafe on arms whose joints are coupled by gravity: the weak
            joints keep full authority and fight the bounded strong ones (with it the
            simulated Panda of ``panda-rope-ball`` diverges 0.36 s after the rope pulls, and
            UR5 in ``generic-rope-ball`` commands 1.35 times its effort limit;
            ``python benchmarks/bounds_modes.py``).
        return_time: Duration of the smooth return to the original trajectory after the
            last flag falls, s; the bounds rise smoothly to the effort limits during it.
        v_zero: |q̂̇_i| below which Remark 1 applies (Strategy 1 on that joint), rad/s.
        phi_p: Obstacle side φ_p,i per joint (only the sign is used). The paper's experiment
            assumes φ_p,i > 0 for all joints, which is the default. Table I uses it only for
            the label: the reaction (l_s, k_s) depends on the signs of τ̂ and q̂̇ alone.
            ``"geometry"``: the simulation computes φ_p from the known obstacle positions
            (:meth:`nsmo.sim.environment.Environment.obstacle_side`); +1 where none is known.
            ``"isolated"``: from the contact isolated from τ̂_d alone (:mod:`nsmo.detect.isolation`; not in the
            paper), as on a real arm: sgn of the fitted contact's joint torque for a push, its opposite for a pull.
        contact: What the isolated contact is, which encoders cannot tell (:mod:`nsmo.detect.isolation`):
            ``"push"`` (a body presses on the arm; default) or ``"pull"`` (a rope, a tether).
        calibrated: The ``[calibrated]`` record of the thresholds file these came from (robot, joints, rate,
            bandwidth, encoder counts, model hash; :mod:`nsmo.detect.provenance`), kept by :meth:`from_toml` and
            :meth:`replace`, checked by :class:`nsmo.ControlCycle`; not a ``[protection]`` key.

    Raises:
        ConfigError: A value of the wrong type, size or range, naming the key (and the file, through
            :meth:`from_tables` / :meth:`from_toml`).
    """

    n: int
    strategy: int = 2
    tau_s: np.ndarray = None
    delta: np.ndarray = None
    k: np.ndarray = None
    k_s: np.ndarray = None
    delta_t: float = 0.05
    debounce: float = 0.0
    hysteresis: float = 0.2
    hold: float = 0.05
    bounds: str = "any"
    return_time: float = 1.0
    v_zero: float = 0.01
    phi_p: np.ndarray | None = field(default=None)
    contact: str = "push"
    c_v: np.ndarray = None
    c_a: np.ndarray = None
    c_u: np.ndarray = None
    tau_cap: np.ndarray = None
    b_0: np.ndarray = None
    b_c: np.ndarray = None
    b_v: np.ndarray = None
    b_velocity: float = 0.01
    b_vmax: np.ndarray = None
    b_lag: np.ndarray = None
    stop_decel: np.ndarray = None
    hold_poles: np.ndarray | None = None
    retract_distance: float = 0.05
    retract_speed: float = 0.5
    admittance_mass: np.ndarray = None
    admittance_damping: np.ndarray = None
    resume: str | None = None
    tau_c: np.ndarray = None
    baseline_time: float = 1.0
    baseline_hold: float = 1.0
    rest_speed: float = 0.01
    rest_accel: float = 0.05
    rest_time: float = 0.5
    calibrated: dict | None = field(default=None, compare=False)

    def __post_init__(self):
        n = self.n
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ConfigError("protection", "n", n, "the number of joints, a positive integer")
        self._check_choices()
        for name, (paper, other) in _PAPER.items():
            value = getattr(self, name)
            setattr(self, name, _vec(name, (paper if n == 2 else other) if value is None else value, n))
        for name in ("k_s", "c_v", "c_a", "c_u", "b_lag"):
            value = getattr(self, name)
            setattr(self, name, _vec(name, (1.0 if name == "k_s" else 0.0) if value is None else value, n))
        for name, default in (("stop_decel", 40.0), ("admittance_mass", 0.2), ("admittance_damping", 5.0)):
            value = getattr(self, name)
            setattr(self, name, _vec(name, default if value is None else value, n))
            if np.any(getattr(self, name) <= 0):
                raise ConfigError("argument", name, getattr(self, name).tolist(), f"a positive number or {n} of them")
        for name in ("retract_distance", "retract_speed"):
            setattr(self, name, _scalar(name, getattr(self, name), "a positive number (rad or rad/s)", positive=True))
        self._check_hold_poles()
        for name in ("b_0", "b_c", "b_v"):
            value = getattr(self, name)
            setattr(self, name, _vec(name, 0.0 if value is None else value, n, signed=True))
        for name in ("delta_t", "debounce", "hold", "return_time", "v_zero"):
            setattr(self, name, _scalar(name, getattr(self, name), "a finite non-negative number (seconds or rad/s)"))
        self.hysteresis = _scalar("hysteresis", self.hysteresis, "a fraction in [0, 1)")
        if not self.hysteresis < 1:
            raise ConfigError("argument", "hysteresis", self.hysteresis, "a fraction in [0, 1)")
        self.b_velocity = _scalar("b_velocity", self.b_velocity, "a positive velocity (rad/s)", positive=True)
        self._check_phi_p()
        if np.any(self.tau_s <= 0):
            raise ConfigError("argument", "tau_s", self.tau_s.tolist(), "positive thresholds (N m or N)")
        self.tau_cap = np.full(n, np.inf) if self.tau_cap is None else _vec("tau_cap", self.tau_cap, n)
        self.tau_c = np.full(n, np.inf) if self.tau_c is None else _vec("tau_c", self.tau_c, n)
        if np.any(self.tau_c <= 0):
            raise ConfigError("argument", "tau_c", self.tau_c.tolist(), "positive change thresholds (N m)")
        self.baseline_time = _scalar("baseline_time", self.baseline_time, "a positive time constant (s)", positive=True)
        self.baseline_hold = _scalar("baseline_hold", self.baseline_hold, "a finite non-negative time (s)")
        self.rest_speed = _scalar("rest_speed", self.rest_speed, "a positive speed (rad/s)", positive=True)
        self.rest_accel = _scalar("rest_accel", self.rest_accel, "a positive acceleration (rad/s²)", positive=True)
        self.rest_time = _scalar("rest_time", self.rest_time, "a finite non-negative time (s)")
        self.b_vmax = np.full(n, np.inf) if self.b_vmax is None else _vec("b_vmax", self.b_vmax, n)
        if np.any(self.b_vmax <= 0):
            raise ConfigError("argument", "b_vmax", self.b_vmax.tolist(), "positive speeds (rad/s)")
        if np.any(self.tau_cap < self.tau_s):
            raise ConfigError("argument", "tau_cap", self.tau_cap.tolist(),
                              f"ceilings at least tau_s = {self.tau_s.tolist()} (the dynamic threshold's floor)")

    def _check_hold_poles(self) -> None:
        """``hold_poles`` as an (n, 2) array of negative poles, or None."""
        if self.hold_poles is None:
            return
        expected = f"two negative poles (rad/s) for every joint, or {self.n} pairs of them"
        try:
            poles = np.array(self.hold_poles, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError("argument", "hold_poles", self.hold_poles, expected) from None
        if poles.shape == (2,):
            poles = np.tile(poles, (self.n, 1))
        if poles.shape != (self.n, 2) or not np.all(np.isfinite(poles)) or np.any(poles >= 0):
            raise ConfigError("argument", "hold_poles", np.asarray(self.hold_poles).tolist(), expected)
        self.hold_poles = poles

    def _check_choices(self) -> None:
        s = self.strategy
        if isinstance(s, str) and s in ("0", "1", "2"):          # as a command line or a hand-written file gives it
            s = int(s)
        if not (_number(s) or isinstance(s, str)) or s not in _STRATEGIES:
            raise ConfigError("argument", "strategy", s, "0 (off), 1 (torque bounds), 2 (trajectory change) or one of "
                                                         + ", ".join(f"'{r}'" for r in REACTIONS))
        self.strategy = s if isinstance(s, str) else int(s)
        if not isinstance(self.bounds, str) or self.bounds not in _BOUNDS:
            raise ConfigError("argument", "bounds", self.bounds, "'any', 'flagged' or 'always'")
        if self.resume is not None and (not isinstance(self.resume, str) or self.resume not in _RESUME):
            raise ConfigError("argument", "resume", self.resume, "'auto' (back to the task) or 'acknowledge' (stay "
                                                                 "stopped until acknowledged)")
        if self.resume_mode == "acknowledge" and self.strategy not in REACTIONS:
            raise ConfigError("argument", "resume", self.resume, f"'auto' with strategy {self.strategy} (Strategies 1 "
                                                                 "and 2 return to the task; a reaction that stays "
                                                                 "stopped is one of " + ", ".join(REACTIONS) + ")")

    @property
    def resume_mode(self) -> str:
        """``resume`` in force: as given, or the reaction's default (``"acknowledge"`` for the stops and retract)."""
        if self.resume is not None:
            return self.resume
        return "acknowledge" if self.strategy in REACTIONS[:4] else "auto"

    @property
    def reaction(self) -> str | None:
        """The reaction of :mod:`nsmo.control.safety` this table asks for, or ``None`` (strategy 0, 1 or 2)."""
        return self.strategy if isinstance(self.strategy, str) else None

    def _check_phi_p(self) -> None:
        if self.contact not in ("push", "pull"):
            raise ConfigError("argument", "contact", self.contact, "'push' (a body presses on the arm) or 'pull' "
                                                                   "(a rope, a tether)")
        named = isinstance(self.phi_p, str)
        if named and self.phi_p not in ("geometry", "isolated"):
            raise ConfigError("argument", "phi_p", self.phi_p, "'geometry', 'isolated' or the obstacle side per joint")
        self.geometric, self.isolated = named and self.phi_p == "geometry", named and self.phi_p == "isolated"
        if self.phi_p is None or named:
            self.phi_p = np.ones(self.n)
            return
        try:
            side = _vec("phi_p", self.phi_p, self.n, signed=True)
        except ConfigError:
            raise ConfigError("argument", "phi_p", self.phi_p,
                              f"'geometry', 'isolated' or the obstacle side per joint (a number or "
                              f"{self.n} numbers)") from None
        self.phi_p = np.sign(side)

    @property
    def dynamic(self) -> bool:
        """Whether the thresholds move with the motion (any of c_v, c_a, c_u, b_0, b_c, b_v non-zero)."""
        return bool(self.c_v.any() or self.c_a.any() or self.c_u.any()) or self.centred

    @property
    def change(self) -> bool:
        """Whether the change detector is on (any finite τ_c)."""
        return bool(np.isfinite(self.tau_c).any())

    @property
    def centred(self) -> bool:
        """Whether the band has a centre (any of b_0, b_c, b_v non-zero)."""
        return bool(self.b_0.any() or self.b_c.any() or self.b_v.any())

    def table(self) -> dict:
        """Every key with the value in force (what a run folder's ``scenario.toml`` records): ``phi_p`` as
        ``"geometry"`` or ``"isolated"`` where it was asked for, and the ceilings left out where there are none (and ``resume`` where
        the reaction's default is in force, so that :meth:`replace` with another strategy gets that one's)."""
        side = "geometry" if self.geometric else "isolated" if self.isolated else None
        return {k: (getattr(self, k) if k != "phi_p" or side is None else side)
                for k in sorted(PROTECTION_KEYS)
                if (k not in ("tau_cap", "b_vmax", "tau_c") or np.isfinite(getattr(self, k)).all())
                and (k != "hold_poles" or self.hold_poles is not None)
                and (k not in ("baseline_time", "baseline_hold", "rest_speed", "rest_accel", "rest_time") or self.change)
                and (k != "resume" or self.resume is not None)}

    def replace(self, **changes) -> "ProtectionParams":
        """A copy with ``changes`` (e.g. ``strategy=0``), validated as any other (a strategy of the paper's drops
        a reaction's ``resume``, which only the reactions of :mod:`nsmo.control.safety` have)."""
        table = self.table()
        if changes.get("strategy", self.strategy) not in REACTIONS and "resume" not in changes:
            table.pop("resume", None)
        return ProtectionParams(n=self.n, **{"calibrated": self.calibrated, **table, **changes})

    @classmethod
    def from_tables(cls, tables, *, n: int, **overrides) -> "ProtectionParams":
        """Parameters from ``[protection]`` tables, each a pair ``(table, source)`` and each later one
        overriding the keys it sets (a scenario's table, then a thresholds file's); ``overrides`` win.

        Raises:
            ConfigError: An unknown key or a bad value, naming the source that set it and ``protection.<key>``.
        """
        merged, origin = {}, {}
        for table, source in tables:
            if not isinstance(table, dict):
                raise ConfigError(source, "protection", table, "a table")
            for key, value in table.items():
                if key not in PROTECTION_KEYS:
                    raise ConfigError(source, f"protection.{key}", value,
                                      "one of the keys " + ", ".join(sorted(PROTECTION_KEYS)))
                merged[key], origin[key] = value, source
        merged.update(overrides)
        try:
            return cls(n=n, **merged)
        except ConfigError as exc:
            source = origin.get(exc.key, "argument" if exc.key in overrides else exc.source)
            raise ConfigError(source, f"protection.{exc.key}", exc.value, exc.expected) from None

    @classmethod
    def from_toml(cls, path, *, n: int, **overrides) -> "ProtectionParams":
        """The ``[protection]`` table of a TOML file (a scenario, or what ``nsmo calibrate`` writes), every key
        checked as in a scenario file; ``overrides`` (e.g. ``strategy=0``) win."""
        from .._toml import load_toml

        data = load_toml(Path(path))
        if "protection" not in data:
            raise ConfigError(str(path), "protection", None, "a [protection] table")
        rec = data.get("calibrated")
        if rec is not None and not isinstance(rec, dict):
            raise ConfigError(str(path), "calibrated", rec, "a [calibrated] table (what nsmo calibrate writes)")
        if rec is not None:
            rec = {**rec, "source": str(path)}
        return cls.from_tables([(data["protection"], str(path))], n=n, **{"calibrated": rec, **overrides})

    def flag(self, dt: float) -> DisturbanceFlag:
        """A :class:`~nsmo.detect.flag.DisturbanceFlag` with these thresholds and settings."""
        return DisturbanceFlag(self.tau_s, dt, debounce=self.debounce, hysteresis=self.hysteresis, hold=self.hold,
                               c_v=self.c_v, c_a=self.c_a, c_u=self.c_u, tau_cap=self.tau_cap, b_0=self.b_0,
                               b_c=self.b_c, b_v=self.b_v, b_velocity=self.b_velocity, b_vmax=self.b_vmax,
                               b_lag=self.b_lag, tau_c=self.tau_c, baseline_time=self.baseline_time,
                               baseline_hold=self.baseline_hold, rest_speed=self.rest_speed, rest_accel=self.rest_accel,
                               rest_time=self.rest_time)


#: The keys of a ``[protection]`` table (scenario files, ``nsmo calibrate`` output): the fields of
#: :class:`ProtectionParams` but ``n`` and ``calibrated``.
PROTECTION_KEYS = frozenset(f.name for f in fields(ProtectionParams) if f.name not in ("n", "calibrated"))
