r"""The gain records of the observer and the controller, and the paper's Section IV presets.

:class:`ObserverGains` carries everything the sliding mode observer (eqs. 12, 14, 15)
needs, :class:`ControllerGains` everything the controller (eqs. 24–30) needs;
:meth:`ObserverGains.paper` and :meth:`ControllerGains.paper` are the paper's printed
values, read as docs/reproduction.md explains.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ..errors import ConfigError, DesignError, InputError
from ..switching import switching_code
from .descriptor import descriptor_form, state_space

__all__ = ["ControllerGains", "ObserverGains", "controller_injection_gain"]

def _to_dict(gains) -> dict[str, Any]:
    """The gain record as JSON-ready values (arrays as nested lists; floats keep every digit)."""
    out = {}
    for f in fields(gains):
        v = getattr(gains, f.name)
        out[f.name] = v.tolist() if isinstance(v, np.ndarray) else (float(v) if isinstance(v, np.floating) else v)
    return out


def _from_dict(cls, data: Any, source: str):
    """A gain record from :func:`_to_dict`'s output; a missing, unknown or malformed entry raises :class:`InputError`."""
    if not isinstance(data, dict):
        raise InputError(source, f"expected a table of {cls.__name__} fields, got {type(data).__name__}")
    names = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise InputError(source, f"unknown {cls.__name__} field(s) {unknown}; known: {sorted(names)}")
    kw = {}
    for name, f in names.items():
        if name not in data:
            if f.default is f.default_factory:   # no default: required
                raise InputError(source, f"missing {cls.__name__} field '{name}'")
            continue
        v = data[name]
        if isinstance(v, list):
            try:
                v = np.array(v, dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"{source}.{name}", f"expected numbers, got {data[name]!r}") from None
        kw[name] = v
    return cls(**kw)


class _GainRecord:
    """What both gain records share: a JSON-ready form that gives the same gains back, bit for bit."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready values (:meth:`from_dict` gives the same gains back, bit for bit)."""
        return _to_dict(self)

    @classmethod
    def from_dict(cls, data: dict, source: str | None = None):
        """Gains from :meth:`to_dict`'s output (e.g. a run folder's ``gains.json``)."""
        return _from_dict(cls, data, source or cls.__name__)

    @classmethod
    def from_json(cls, path, key: str | None = None):
        """Gains from a JSON file: :meth:`to_dict`'s output, or the table ``key`` of it where it has one (a run
        folder's ``gains.json`` holds ``observer`` and ``controller``). Raises ConfigError naming the file."""
        import json
        from pathlib import Path

        try:
            doc = json.loads(Path(path).read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(str(path), "<file>", str(path), f"readable JSON gains ({exc})") from None
        return cls.from_dict(doc.get(key, doc) if key is not None and isinstance(doc, dict) else doc, str(path))


# The paper's Section IV numbers (n = 2). See docs/reproduction.md for what is inconsistent.
PAPER_PHI = 36.0                         # printed as Φ = −36 I_n; the text requires Φ > 0
PAPER_L = (144.6, 5241.8, 262.1)          # L̄ printed transposed (2 x 6): blocks L1, L2, L3 (x I_n)
PAPER_KAPPA = 0.1
PAPER_F_M, PAPER_F_m, PAPER_GAMMA = 20.0, 360.0, 100.0
PAPER_H = 0.0115                          # printed as H = −0.0115 I_n
PAPER_ETA = 6.6282e-11
PAPER_VARTHETA = 0.01
PAPER_K = ((-50.0, 0.0, 0.0, 0.0), (0.0, -50.0, 0.0, 0.0), (-630.0, 0.0, -313.0 / 5.0, 0.0), (0.0, -4410.0, 0.0, -143.0))


# ---------------------------------------------------------------------------- gain containers


@dataclass(frozen=True)
class ObserverGains(_GainRecord):
    r"""Everything the sliding mode observer (eqs. 12, 14, 15) needs.

    Attributes:
        Phi: Scaling matrix Φ of eq. (10), n x n.
        L: Observer gain :math:`\bar L` of eq. (12), 3n x n.
        H: Switching-surface matrix of eq. (15), n x n (s = H C̄ ē = H (q̂ − q)).
        rho: Switching gain of eq. (14), per joint, in units of f_d (rad/s² or m/s²):
            :math:`\rho = f_M + \max|\lambda(\Phi^{-1})| f_m + \zeta`.
        switching: ``"sign"`` (the paper), ``"sat"`` or ``"tanh"`` (see :mod:`nsmo.switching`).
        boundary_layer: Half-width ε of the continuous switching functions, in units of s.
        substeps: Internal integration steps per sample (≥ 1); the switching term and
            g(x̂, u) are re-evaluated at every sub-step.
        name: Label used in reports.
        bandwidth: The observer bandwidth ω the gains were designed for, rad/s (NaN if unknown).
        note: How the design chose it (e.g. "capped by the rate"), for reports.
    """

    Phi: np.ndarray
    L: np.ndarray
    H: np.ndarray
    rho: np.ndarray
    switching: str = "sign"
    boundary_layer: float = 1e-6
    substeps: int = 1
    name: str = "custom"
    bandwidth: float = float("nan")
    note: str = ""

    @property
    def n(self) -> int:
        return self.Phi.shape[0]

    def validate(self, n: int) -> "ObserverGains":
        """Check shapes and values for an n-joint robot; raise :class:`InputError`/`DesignError`."""
        if self.Phi.shape != (n, n):
            raise InputError("gains.Phi", f"expected shape ({n}, {n}) for a {n}-joint robot, got {self.Phi.shape}")
        if self.L.shape != (3 * n, n):
            raise InputError("gains.L", f"expected shape ({3 * n}, {n}), got {self.L.shape}")
        if self.H.shape != (n, n):
            raise InputError("gains.H", f"expected shape ({n}, {n}), got {self.H.shape}")
        if np.shape(self.rho) != (n,) or np.any(np.asarray(self.rho) < 0):
            raise InputError("gains.rho", f"expected {n} non-negative switching gains, got {self.rho!r}")
        for name in ("Phi", "L", "H", "rho"):
            if not np.isfinite(getattr(self, name)).all():
                raise InputError(f"gains.{name}", "contains NaN or inf")
        switching_code(self.switching, self.boundary_layer)
        if not isinstance(self.substeps, (int, np.integer)) or self.substeps < 1:
            raise InputError("gains.substeps", f"expected an integer >= 1, got {self.substeps!r}")
        return self

    @classmethod
    def paper(cls, n: int = 2, *, as_printed: bool = False, switching: str = "sign",
              boundary_layer: float = 1e-4, zeta: float = 0.1, substeps: int = 1) -> "ObserverGains":
        r"""The paper's Section IV observer, for n joints (the paper has n = 2).

        Printed: Φ = −36 I, L̄ = [144.6 I, 5241.8 I, 262.1 I] (printed transposed),
        f_M = 20, f_m = 360, H = −0.0115 I. The switching gain of eq. (14) is
        :math:`\rho = f_M + \max|\lambda(\Phi^{-1})| f_m + \zeta = 20 + 360/36 + \zeta`; the
        paper does not print ζ (default 0.1 here, ζ ≪ 30 as eq. 14 asks).

        The printed values are inconsistent (docs/reproduction.md): the printed L̄
        is exactly eq. (44)–(45) with **Φ = +36 I** and κ = 36.1, and with Φ = −36 I
        it makes the error matrix unstable (an eigenvalue ≈ +36). By default this
        preset therefore uses Φ = +36 I, as the text's Φ > 0 requires, and H = +0.0115 I
        so that Φ·H > 0, the sign that makes the switching term restoring (with
        Φ = −36 the printed H = −0.0115 has that same product sign).

        Args:
            as_printed: Use Φ = −36 I and H = −0.0115 I literally (the observer diverges).
            switching, boundary_layer, substeps: See :class:`ObserverGains`.
            zeta: ζ of eq. (14).
        """
        sgn = -1.0 if as_printed else 1.0
        Phi = sgn * PAPER_PHI * np.eye(n)
        L = np.vstack([c * np.eye(n) for c in PAPER_L])
        H = sgn * PAPER_H * np.eye(n)
        rho = np.full(n, PAPER_F_M + PAPER_F_m / PAPER_PHI + zeta)
        name = "paper" + ("-as-printed" if as_printed else "") + ("" if switching == "sign" else f"/{switching}")
        return cls(Phi, L, H, rho, switching, boundary_layer, substeps, name, note="the paper's Section IV gains")


@dataclass(frozen=True)
class ControllerGains(_GainRecord):
    r"""Everything the sliding mode controller (eqs. 24–30) needs.

    Attributes:
        K: Tracking gain of eq. (24)/(27), 2n x 2n (A + K Hurwitz).
        G: Switching-surface weight of eq. (24), 2n x 2n, positive definite.
        L1: Gain of the injection term :math:`-\bar L_1(y - C\hat x)` of eq. (29), 2n x n. Eq. (29)
            uses the first 2n rows of :math:`\bar L`; but the estimate's actual injection is
            the first 2n rows of :math:`\bar E^{-1}\bar L`, i.e. :math:`\bar L_1 - B_f\Phi^{-1}\bar L_3`
            (eq. 22's :math:`-B_f\Phi^{-1}\dot{\hat f}_d` holds the rest), and with a small Φ
            the two differ by orders of magnitude. See :func:`controller_injection_gain`.
        rho: Magnitude of the switching term :math:`\hat{\mathscr U}_s` of eq. (30), per joint,
            in units of acceleration (rad/s²); it reaches the torque through M(q̂) (eq. 28).
        switching, boundary_layer: As for the observer, applied to ŝ.
        compensate_disturbance: Add the estimated disturbance −τ̂_d to u (not in the paper; off by default).
        sign30: +1 applies the switching term with the sign Theorem 2's proof (31)–(32) needs;
            −1 with the sign eq. (30) prints (which pushes ŝ away from 0; docs/reproduction.md).
        name: Label used in reports.
    """

    K: np.ndarray
    G: np.ndarray
    L1: np.ndarray
    rho: np.ndarray
    switching: str = "sign"
    boundary_layer: float = 1e-2
    compensate_disturbance: bool = False
    sign30: float = 1.0
    name: str = "custom"

    def validate(self, n: int) -> "ControllerGains":
        for name, shape in (("K", (2 * n, 2 * n)), ("G", (2 * n, 2 * n)), ("L1", (2 * n, n))):
            val = getattr(self, name)
            if val.shape != shape:
                raise InputError(f"gains.{name}", f"expected shape {shape} for a {n}-joint robot, got {val.shape}")
            if not np.isfinite(val).all():
                raise InputError(f"gains.{name}", "contains NaN or inf")
        if np.shape(self.rho) != (n,) or np.any(np.asarray(self.rho) < 0) or not np.isfinite(self.rho).all():
            raise InputError("gains.rho", f"expected {n} non-negative switching gains, got {self.rho!r}")
        switching_code(self.switching, self.boundary_layer)
        A, _, _ = state_space(n)
        eig = np.linalg.eigvals(A + self.K)
        if np.max(eig.real) >= 0:
            raise DesignError("A + K is not Hurwitz (eq. 27)", eigenvalues=eig)
        if self.sign30 not in (1.0, -1.0):
            raise InputError("gains.sign30", f"expected +1 or -1, got {self.sign30!r}")
        if np.min(np.linalg.eigvalsh(0.5 * (self.G + self.G.T))) <= 0:
            raise DesignError("G must be positive definite (eq. 24)", eigenvalues=np.linalg.eigvalsh(self.G))
        return self

    @classmethod
    def paper(cls, observer: ObserverGains | None = None, *, switching: str = "sign",
              boundary_layer: float = 1e-2, rho: float | None = None,
              as_printed_sign: bool = False, injection: str = "printed") -> "ControllerGains":
        r"""The paper's Section IV controller (n = 2): K as printed, G = I₄, ϑ = 0.01.

        Eq. (30) with the printed f_M = 20, f_m = 360 and |Φ| = 36 gives the switching
        magnitude :math:`\|B_f\Phi^{-1}f_m\| + \|B_f f_M + B_f\Phi^{-1}f_m\| + \vartheta
        = 10 + 30 + 0.01 = 40.01` rad/s²; through M(q̂) that is about ±18 N m on
        joint 1 and ±9 N m on joint 2, far above the protection thresholds τ_s = (0.9, 1.9) N m
        (docs/reproduction.md). Pass ``rho`` to use another magnitude.

        Args:
            observer: The observer gains whose :math:`\bar L_1` enters eq. (29); default the paper's.
            switching, boundary_layer: Switching function applied to ŝ.
            rho: Override the switching magnitude (rad/s²).
            as_printed_sign: Apply eq. (30) with its printed sign (``sign30 = -1``).
            injection: Which :math:`\bar L_1` enters eq. (29); see :func:`controller_injection_gain`.
        """
        observer = observer or ObserverGains.paper()
        n = 2
        if observer.n != n:
            raise InputError("observer", f"the paper's controller is for n = 2, got observer gains for n = {observer.n}")
        K = np.array(PAPER_K)
        phi = PAPER_PHI
        literal = PAPER_F_m / phi + (PAPER_F_M + PAPER_F_m / phi) + PAPER_VARTHETA
        r = np.full(n, literal if rho is None else float(rho))
        name = "paper" + ("" if switching == "sign" else f"/{switching}")
        return cls(K=K, G=np.eye(2 * n), L1=controller_injection_gain(observer, injection), rho=r,
                   switching=switching, boundary_layer=boundary_layer, sign30=-1.0 if as_printed_sign else 1.0,
                   name=name)


def controller_injection_gain(observer: ObserverGains, kind: str = "printed") -> np.ndarray:
    r"""The gain :math:`\bar L_1` of the term :math:`-\bar L_1(y - C\hat x)` in eq. (29).

    Args:
        observer: The observer gains.
        kind: ``"printed"``: the first 2n rows of :math:`\bar L`, as eq. (29) writes it;
            ``"effective"``: the first 2n rows of :math:`\bar E^{-1}\bar L`, the injection the
            estimate :math:`\hat x` actually receives (eq. 22 with the measured part of
            :math:`-B_f\Phi^{-1}\dot{\hat f}_d` included), which is what cancels it in eq. (23);
            ``"none"``: zero, i.e. the term is left out and no measurement noise is fed
            straight into the torque.
    """
    n = observer.n
    if kind == "printed":
        return observer.L[: 2 * n].copy()
    if kind == "effective":
        return (descriptor_form(n, observer.Phi, require_positive=False).E_inv @ observer.L)[: 2 * n]
    if kind == "none":
        return np.zeros((2 * n, n))
    raise InputError("injection", f"expected 'printed', 'effective' or 'none', got {kind!r}")
