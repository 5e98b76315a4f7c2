r"""Design of the observer and controller gains (paper Sections III.A–B, Appendices I–II).

Plain functions on numpy arrays, in the style of ``python-control``:

* :func:`lemma1_gain` — observer gain :math:`\bar L = \bar E \bar Q^{-1}\bar C^T` from the
  Lyapunov equation (44) (Lemma 1 / Appendix II);
* :func:`place_observer` — observer gain placing the poles of :math:`\bar E^{-1}(\bar A-\bar L\bar C)`;
* :func:`observer_poles` / :func:`check_observer` — those eigenvalues, and a Hurwitz check;
* :func:`appendix1_lmi` — the LMI (40)–(42), min η, for :math:`\bar P` and H;
* :func:`theorem1_feasible` / :func:`certify_gamma` — Theorem 1's condition (17) as a
  rigorous LMI, and the largest Lipschitz constant it certifies (bisection);
* :func:`lipschitz_constant` — an estimate of γ of eq. (4) from Pinocchio's ABA derivatives;
* :func:`place_controller` — the controller gain K with A + K Hurwitz (eq. 27);
* :func:`design_observer`, :func:`design_controller` — recommended designs for any robot.

The gain containers :class:`ObserverGains` and :class:`ControllerGains` carry
everything the observer and controller need, including the paper's Section IV
presets (:meth:`ObserverGains.paper`, :meth:`ControllerGains.paper`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from .descriptor import Descriptor, descriptor_form, state_space
from .errors import DesignError, InputError
from .switching import switching_code

__all__ = [
    "ControllerGains",
    "LipschitzEstimate",
    "LmiResult",
    "ObserverGains",
    "appendix1_lmi",
    "certify_gamma",
    "hinf_norm",
    "check_observer",
    "controller_injection_gain",
    "design_controller",
    "design_observer",
    "design_report",
    "lemma1_gain",
    "lipschitz_constant",
    "observer_poles",
    "place_controller",
    "place_observer",
    "theorem1_feasible",
]

# The paper's Section IV numbers (n = 2). See docs/reproduction.md for what is inconsistent.
PAPER_PHI = 36.0                         # printed as Φ = −36 I_n; the text requires Φ > 0
PAPER_L = (144.6, 5241.8, 262.1)          # L̄ printed transposed (2 x 6): blocks L1, L2, L3 (x I_n)
PAPER_KAPPA = 0.1
PAPER_F_M, PAPER_F_m, PAPER_GAMMA = 20.0, 360.0, 100.0
PAPER_H = 0.0115                          # printed as H = −0.0115 I_n
PAPER_ETA = 6.6282e-11
PAPER_VARTHETA = 0.01
PAPER_K = ((-50.0, 0.0, 0.0, 0.0), (0.0, -50.0, 0.0, 0.0), (-630.0, 0.0, -313.0 / 5.0, 0.0), (0.0, -4410.0, 0.0, -143.0))


def _diag(x, n: int, name: str) -> np.ndarray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        return np.full(n, float(arr))
    if arr.shape != (n,):
        raise InputError(name, f"expected a scalar or {n} values, got shape {arr.shape}")
    return arr.copy()


# ---------------------------------------------------------------------------- gain containers


@dataclass(frozen=True)
class ObserverGains:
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
    """

    Phi: np.ndarray
    L: np.ndarray
    H: np.ndarray
    rho: np.ndarray
    switching: str = "sign"
    boundary_layer: float = 1e-6
    substeps: int = 1
    name: str = "custom"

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

    def with_switching(self, switching: str, boundary_layer: float | None = None) -> "ObserverGains":
        """A copy with another switching function (and boundary layer)."""
        bl = self.boundary_layer if boundary_layer is None else boundary_layer
        return replace(self, switching=switching, boundary_layer=bl, name=f"{self.name}/{switching}")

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
        return cls(Phi, L, H, rho, switching, boundary_layer, substeps, name)


@dataclass(frozen=True)
class ControllerGains:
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


# ---------------------------------------------------------------------------- observer gain design


def observer_poles(desc: Descriptor, L) -> np.ndarray:
    r"""Eigenvalues of :math:`\bar E^{-1}(\bar A - \bar L\bar C)`, sorted by real part."""
    eig = np.linalg.eigvals(desc.error_matrix(L))
    return eig[np.argsort(eig.real)]


def check_observer(desc: Descriptor, L) -> np.ndarray:
    r"""Return the error matrix's eigenvalues, or raise :class:`DesignError` if it is not Hurwitz (Lemma 1)."""
    eig = observer_poles(desc, L)
    if np.max(eig.real) >= 0:
        raise DesignError("the observer error matrix E^-1 (A - L C) is not Hurwitz", eigenvalues=eig)
    return eig


def lemma1_gain(desc: Descriptor, kappa: float, *, relative: bool = False) -> np.ndarray:
    r"""Observer gain of Lemma 1 / Appendix II: :math:`\bar L = \bar E\bar Q^{-1}\bar C^T` (eq. 45).

    :math:`\bar Q \succ 0` solves eq. (44). Substituting (45) into (44) gives the
    Lyapunov equation :math:`\bar Q(-\tilde A) + (-\tilde A)^T\bar Q = -\bar C^T\bar C` with
    :math:`\tilde A = \kappa I + \bar E^{-1}\bar A`, solvable with :math:`\bar Q \succ 0`
    when condition (43), :math:`-\tilde A` Hurwitz, holds, i.e. κ > max λ(Φ). Then
    :math:`\kappa I + \bar E^{-1}(\bar A - \bar L\bar C) = -\bar Q^{-1}\tilde A^T\bar Q`,
    so the observer poles are :math:`-2\kappa` (2n times) and :math:`-2\kappa + \lambda_i(\Phi)`.

    Args:
        desc: The descriptor form.
        kappa: κ of eqs. (43)–(44).
        relative: Read ``kappa`` as the margin over max λ(Φ), i.e. use κ + max λ(Φ).
            With the paper's κ = 0.1 and Φ = 36 I this reproduces the printed L̄.

    Raises:
        DesignError: Condition (43) fails (the eigenvalues of −(κI + Ē⁻¹Ā) are reported).
    """
    k = float(kappa) + (float(np.max(np.linalg.eigvals(desc.Phi).real)) if relative else 0.0)
    At = k * np.eye(3 * desc.n) + desc.E_inv @ desc.A_bar
    eig = np.linalg.eigvals(-At)
    if np.max(eig.real) >= 0:
        raise DesignError(
            f"condition (43) fails for kappa = {k:g}: -(kappa I + E^-1 A) is not Hurwitz (needs kappa > max eig(Phi))",
            eigenvalues=eig,
        )
    Q = sla.solve_continuous_lyapunov((-At).T, -desc.C_bar.T @ desc.C_bar)
    Q = 0.5 * (Q + Q.T)
    return desc.E_bar @ np.linalg.solve(Q, desc.C_bar.T)


def _phi_diagonal(desc: Descriptor) -> np.ndarray:
    Phi = desc.Phi
    if np.max(np.abs(Phi - np.diag(np.diag(Phi)))) > 0:
        raise DesignError("place_observer needs a diagonal Phi (the joints then decouple)")
    return np.diag(Phi).copy()


def _characteristic_polynomials(poles, n: int, order: int, what: str) -> np.ndarray:
    """Real monic characteristic polynomials (n, order + 1) from ``order`` poles per joint (or for all)."""
    P = np.asarray(poles, dtype=complex)
    if P.shape == (order,):
        P = np.tile(P, (n, 1))
    if P.shape != (n, order):
        raise InputError("poles", f"expected {order} poles or an ({n}, {order}) array, got shape {P.shape}")
    if np.max(P.real) >= 0:
        raise DesignError(f"requested {what} poles are not all in the open left half-plane", eigenvalues=P.ravel())
    out = np.zeros((n, order + 1))
    for i in range(n):
        c = np.poly(P[i])
        if np.max(np.abs(c.imag)) > 1e-9 * np.max(np.abs(c)):
            raise DesignError(f"complex {what} poles must come in conjugate pairs", eigenvalues=P[i])
        out[i] = c.real
    return out


def place_observer(desc: Descriptor, poles) -> np.ndarray:
    r"""Observer gain :math:`\bar L` placing the poles of :math:`\bar E^{-1}(\bar A - \bar L\bar C)`.

    With Φ diagonal the error dynamics decouple per joint into

    .. math::

        \begin{bmatrix} -L_{1} & 1 & 0 \\ -(L_{2} - L_{3}/\phi) & 0 & 1 \\ -L_{3} & 0 & -\phi \end{bmatrix},
        \quad \det(sI - \cdot) = s^3 + (L_1+\phi)s^2 + (L_1\phi + L_2')s + (L_2'\phi + L_3),

    with :math:`L_2' = L_2 - L_3/\phi`, so the gains follow from the desired
    characteristic polynomial by matching coefficients (multiple poles allowed).

    Args:
        desc: The descriptor form (Φ diagonal).
        poles: Three poles used for every joint, or an (n, 3) array of per-joint poles.
            Complex poles must come in conjugate pairs; all must have negative real part.
    """
    phi = _phi_diagonal(desc)
    n = desc.n
    L = np.zeros((3 * n, n))
    for i, (_, a2, a1, a0) in enumerate(_characteristic_polynomials(poles, n, 3, "observer")):
        L1 = a2 - phi[i]
        L2p = a1 - L1 * phi[i]
        L3 = a0 - L2p * phi[i]
        L[i, i], L[n + i, i], L[2 * n + i, i] = L1, L2p + L3 / phi[i], L3
    return L


# ---------------------------------------------------------------------------- Appendix I LMI and Theorem 1


@dataclass(frozen=True)
class LmiResult:
    r"""Result of :func:`appendix1_lmi`.

    Attributes:
        P: The Lyapunov matrix :math:`\bar P` (3n x 3n).
        H: The switching-surface matrix (n x n).
        eta: The optimal η of (41).
        residual: :math:`\|(H\bar C)^T - \bar P\bar E^{-1}\bar B_f\|_2` (√η at the optimum).
        relative_residual: residual / :math:`\|\bar P\bar E^{-1}\bar B_f\|_2`: how far (16) is from holding.
        p33_min: Smallest eigenvalue of the f_d block of :math:`\bar P`. Constraint (16) forces
            this block to 0 (see :func:`appendix1_lmi`), so a small η comes with a nearly
            singular :math:`\bar P`.
        status: The solver's status.
        gamma: The γ used in the Theorem 1 constraint.
    """

    P: np.ndarray
    H: np.ndarray
    eta: float
    residual: float
    relative_residual: float
    p33_min: float
    status: str
    gamma: float


def _balanced(desc: Descriptor, L) -> tuple[np.ndarray, np.ndarray]:
    """Error matrix and the diagonal scaling D that balances it (D⁻¹ A_e D has rows/columns of similar norm).

    High-gain observers have entries from 1 to 1e6 in A_e; the LMIs are solved for
    P' = D P D (a congruence, so feasibility is unchanged) to keep the solver accurate.
    """
    Ae = desc.error_matrix(L)
    _, (scale, _) = sla.matrix_balance(Ae, permute=False, separate=True)
    return Ae, np.asarray(scale, dtype=float)


def _lipschitz_lmi(desc: Descriptor, Ae: np.ndarray, D: np.ndarray, gamma2, Pb, margin: float):
    r"""Theorem 1's LMI (our rigorous form of eq. 17) in balanced coordinates e = D e_b; see :func:`theorem1_feasible`."""
    import cvxpy as cp

    n = desc.n
    Dm, Dinv = np.diag(D), np.diag(1.0 / D)
    Ab = Dinv @ Ae @ Dm
    Bb = Dinv @ desc.B_bar                     # Ē⁻¹B̄ = B̄
    Tx = np.hstack([np.eye(2 * n), np.zeros((2 * n, n))]) @ Dm
    top = Pb @ Ab + Ab.T @ Pb + gamma2 * (Tx.T @ Tx) + margin * np.eye(3 * n)
    M = cp.bmat([[top, Pb @ Bb], [Bb.T @ Pb, -np.eye(n)]])
    return 0.5 * (M + M.T) << 0


def _solve(prob, solver: str | None) -> str:
    import cvxpy as cp

    solvers = [solver] if solver else ["CLARABEL", "SCS"]
    last = "not solved"
    for s in solvers:
        try:
            with warnings.catch_warnings():  # "inaccurate" is reported through the status instead
                warnings.simplefilter("ignore", UserWarning)
                prob.solve(solver=s)
            last = prob.status
            if prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
                return last
        except cp.error.SolverError as exc:
            last = f"{s}: {exc}"
    return last


def appendix1_lmi(desc: Descriptor, L, *, gamma: float = 0.0, margin: float = 1e-6,
                  solver: str | None = None) -> LmiResult:
    r"""Solve the LMI group of Appendix I: min η subject to (42) and Theorem 1's condition.

    Variables :math:`\bar P = \bar P^T \succeq 0`, H, η. Eq. (40) is read with the
    dimensions that make sense, :math:`X = (H\bar C)^T - \bar P\bar E^{-1}\bar B_f`
    (3n x n), and (42) is its Schur form :math:`[[-\eta I, X^T], [X, -I]] \preceq 0`.
    Without a stability constraint :math:`\bar P = 0, H = 0` is optimal, so the group
    includes Theorem 1's condition as certified by :func:`theorem1_feasible` (with
    γ = ``gamma`` and the strict inequality as ≤ −``margin`` I).

    Note that (16) can hold exactly only with H = 0: :math:`\bar E^{-1}\bar B_f = [0; 0; \Phi]`,
    so (16) reads :math:`[H^T; 0; 0] = \bar P_{:,3}\Phi`, forcing the f_d block
    :math:`\bar P_{33} = 0` and hence, for :math:`\bar P \succeq 0`, the whole third block
    row, H included, to vanish. A small η is reached by a nearly singular
    :math:`\bar P` (reported as ``p33_min``); H's size then follows the solver's path,
    only its sign pattern carries information.

    Raises:
        DesignError: The LMI is infeasible (solver status attached).
    """
    import cvxpy as cp

    n = desc.n
    Ae, D = _balanced(desc, L)
    Pb = cp.Variable((3 * n, 3 * n), symmetric=True)      # P̄ = D⁻¹ Pb D⁻¹
    H = cp.Variable((n, n))
    eta = cp.Variable(nonneg=True)
    EBf = desc.E_inv @ desc.Bf_bar
    X = desc.C_bar.T @ H.T - np.diag(1.0 / D) @ Pb @ np.diag(1.0 / D) @ EBf
    schur = cp.bmat([[-eta * np.eye(n), X.T], [X, -np.eye(3 * n)]])
    cons = [Pb >> 0, 0.5 * (schur + schur.T) << 0, _lipschitz_lmi(desc, Ae, D, float(gamma) ** 2, Pb, margin)]
    prob = cp.Problem(cp.Minimize(eta), cons)
    status = _solve(prob, solver)
    if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or Pb.value is None:
        raise DesignError(f"the Appendix I LMI (40)-(42) with gamma = {gamma:g} is infeasible", status=status,
                          eigenvalues=observer_poles(desc, L))
    Pv = (Pb.value + Pb.value.T) / 2 / np.outer(D, D)
    Hv = H.value
    res = float(np.linalg.norm(desc.C_bar.T @ Hv.T - Pv @ EBf, 2))
    rel = res / max(float(np.linalg.norm(Pv @ EBf, 2)), 1e-300)
    p33 = float(np.min(np.linalg.eigvalsh(Pv[2 * n:, 2 * n:])))
    return LmiResult(Pv, Hv, float(eta.value), res, rel, p33, status, float(gamma))


def theorem1_feasible(desc: Descriptor, L, gamma: float, *, margin: float = 1e-6,
                      solver: str | None = None) -> tuple[bool, np.ndarray | None, str]:
    r"""Check Theorem 1's condition (17) for Lipschitz constant γ as a real LMI.

    The paper leaves :math:`T_e` undefined and its bound (48),
    :math:`2\bar e^T\bar P\bar B e_g \le 2\gamma\bar e^T\bar P|\bar B|T_e\bar e`, is not a
    valid quadratic-form bound. nsmo certifies instead the standard Lipschitz-observer
    condition: with :math:`T_x = [I_{2n}\; 0]` (g depends on x, not on f_d) and
    :math:`\|e_g\| \le \gamma\|T_x\bar e\|`, there is :math:`\bar P \succ 0` with

    .. math::

        \begin{bmatrix} \bar P A_e + A_e^T\bar P + \gamma^2 T_x^T T_x & \bar P\bar B \\
        \bar B^T\bar P & -I \end{bmatrix} \prec 0,
        \qquad A_e = \bar E^{-1}(\bar A - \bar L\bar C),

    which by Young's inequality (:math:`2a^Tb \le a^Ta + b^Tb`) gives
    :math:`\dot V = \dot{\bar e}^T\bar P\bar e + \bar e^T\bar P\dot{\bar e} < 0` for every
    such :math:`e_g` when :math:`\bar f = 0`; with :math:`\bar f \neq 0` and H = 0 (the only
    exact solution of (16)) it gives input-to-state stability, not asymptotic stability.
    Strict inequalities are imposed as ≤ −``margin`` I (and :math:`\bar P \succeq` ``margin`` I), in
    coordinates that balance :math:`A_e` (a congruence, which does not change feasibility).

    Returns:
        (feasible, P̄ or None, solver status)
    """
    return _Theorem1(desc, L, margin, solver)(gamma)


def _theorem1_margin(desc: Descriptor, Ae: np.ndarray, P: np.ndarray, gamma: float) -> float:
    """Largest eigenvalue of Theorem 1's matrix (negative: the condition holds for this P̄), scaled by ‖P̄‖."""
    n = desc.n
    if np.min(np.linalg.eigvalsh(P)) <= 0:
        return 1.0
    Tx = np.hstack([np.eye(2 * n), np.zeros((2 * n, n))])
    PB = P @ desc.B_bar
    M = np.block([[P @ Ae + Ae.T @ P + gamma**2 * Tx.T @ Tx, PB], [PB.T, -np.eye(n)]])
    return float(np.max(np.linalg.eigvalsh(0.5 * (M + M.T)))) / max(1.0, float(np.linalg.norm(P, 2)))


class _Theorem1:
    """The Theorem 1 feasibility problem built once, with γ² as a cvxpy parameter (fast bisection)."""

    def __init__(self, desc: Descriptor, L, margin: float, solver: str | None):
        import cvxpy as cp

        n = desc.n
        self.desc = desc
        self.Ae, self.D = Ae, _ = _balanced(desc, L)
        self.Pb = cp.Variable((3 * n, 3 * n), symmetric=True)
        self.g2 = cp.Parameter(nonneg=True)
        cons = [self.Pb >> margin * np.eye(3 * n), _lipschitz_lmi(desc, Ae, self.D, self.g2, self.Pb, margin)]
        self.prob = cp.Problem(cp.Minimize(0), cons)
        self.solver = solver

    def __call__(self, gamma: float) -> tuple[bool, np.ndarray | None, str]:
        import cvxpy as cp

        self.g2.value = float(gamma) ** 2
        status = _solve(self.prob, self.solver)
        P = None
        if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and self.Pb.value is not None:
            P = (self.Pb.value + self.Pb.value.T) / 2 / np.outer(self.D, self.D)
            # Solvers can report "optimal" on an infeasible, badly conditioned SDP: check the
            # returned P̄ in the original inequality itself.
            if _theorem1_margin(self.desc, self.Ae, P, gamma) >= 0:
                status, P = f"{status} (returned P fails the check)", None
        return P is not None, P, status


def hinf_norm(A: np.ndarray, B: np.ndarray, C: np.ndarray, *, rtol: float = 1e-6) -> float:
    r"""H∞ norm of :math:`C(sI - A)^{-1}B` for Hurwitz A (Boyd–Balakrishnan–Bruinsma–Steinbuch bisection).

    ℓ > ‖G‖∞ iff the Hamiltonian :math:`[[A, BB^T/\ell^2], [-C^TC, -A^T]]` has no eigenvalue on
    the imaginary axis; the bracket starts from a frequency sweep's lower bound.
    """
    nx = A.shape[0]
    w = np.concatenate([[0.0], np.logspace(-3, 7, 400)])
    I = np.eye(nx)
    lo = max(float(np.linalg.norm(C @ np.linalg.solve(1j * wk * I - A, B), 2)) for wk in w)
    hi = 2.0 * lo + 1e-300

    def crosses(level: float) -> bool:
        Hm = np.block([[A, (B @ B.T) / level**2], [-C.T @ C, -A.T]])
        ev = np.linalg.eigvals(Hm)
        return bool(np.any(np.abs(ev.real) < 1e-9 * max(1.0, np.max(np.abs(ev)))))

    while crosses(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if crosses(mid):
            lo = mid
        else:
            hi = mid
    return hi


def certify_gamma(desc: Descriptor, L, *, rtol: float = 1e-6) -> float:
    r"""The largest Lipschitz constant γ for which Theorem 1's condition holds (supremum).

    By the bounded real lemma, the LMI of :func:`theorem1_feasible` is feasible exactly
    when :math:`\gamma\,\|T_x(sI - A_e)^{-1}\bar B\|_\infty < 1`, so the certified γ is
    :math:`1/\|T_x(sI - A_e)^{-1}\bar B\|_\infty`, computed to ``rtol`` by
    :func:`hinf_norm` (the same bisection a numerical LMI solver would need many SDPs
    for, and more reliable near the boundary). :func:`theorem1_feasible` confirms any
    γ below it with an explicit :math:`\bar P`.

    Raises:
        DesignError: The error matrix is not Hurwitz (then no γ ≥ 0 is certified).
    """
    check_observer(desc, L)
    n = desc.n
    Tx = np.hstack([np.eye(2 * n), np.zeros((2 * n, n))])
    return 1.0 / hinf_norm(desc.error_matrix(L), desc.B_bar, Tx, rtol=rtol)


# ---------------------------------------------------------------------------- Lipschitz constant of g


@dataclass(frozen=True)
class LipschitzEstimate:
    r"""Result of :func:`lipschitz_constant`.

    Attributes:
        gamma: max over the samples of :math:`\|\partial g/\partial x\|_2`.
        q, v, u: The sample where the maximum was found.
        samples: How many samples were evaluated.
    """

    gamma: float
    q: np.ndarray
    v: np.ndarray
    u: np.ndarray
    samples: int


def lipschitz_constant(robot, *, v_max=None, u_max=None, q_min=None, q_max=None, samples: int = 2000,
                       seed: int = 0) -> LipschitzEstimate:
    r"""Estimate γ of Assumption 1 (eq. 4) for :math:`g(x,u) = M^{-1}(q)[u - C(q,\dot q)\dot q - G(q) - F(\dot q)]`.

    On a box :math:`q \in [q_{min}, q_{max}]`, :math:`|\dot q| \le v_{max}`,
    :math:`|u| \le u_{max}`, the Lipschitz constant in x is the largest spectral norm of
    the Jacobian :math:`[\partial g/\partial q,\ \partial g/\partial \dot q]`, which
    Pinocchio's analytical ABA derivatives give exactly at each point (friction's
    :math:`-M^{-1}\partial F/\partial\dot q` added). The box is sampled at its
    corners' extremes and at random (a sampled maximum: an estimate, not a bound).

    Args:
        robot: A :class:`nsmo.Robot`.
        v_max, u_max: Velocity and torque bounds (default: the robot's limits, or 3 rad/s
            and 10 N m where the URDF gives none).
        q_min, q_max: Position box (default: the limits; ±π for continuous joints).
    """
    n = robot.n
    vmax = _diag(np.where(np.isfinite(robot.v_max), robot.v_max, 3.0) if v_max is None else v_max, n, "v_max")
    umax = _diag(np.where(np.isfinite(robot.tau_max), robot.tau_max, 10.0) if u_max is None else u_max, n, "u_max")
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi) if q_min is None else _diag(q_min, n, "q_min")
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi) if q_max is None else _diag(q_max, n, "q_max")
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    best = (-1.0, None, None, None)
    for k in range(int(samples)):
        q = rng.uniform(lo, hi)
        # Half the samples at the velocity/torque box's vertices, where |dg/dx| is largest.
        if k % 2:
            v = vmax * rng.choice([-1.0, 1.0], n)
            u = umax * rng.choice([-1.0, 1.0], n)
        else:
            v = rng.uniform(-vmax, vmax)
            u = rng.uniform(-umax, umax)
        tau = u - robot._friction(v)
        pin.computeABADerivatives(robot.model, data, q, v, tau)
        Minv = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        dF = robot.viscous + robot.coulomb / robot.coulomb_velocity * (1.0 - np.tanh(v / robot.coulomb_velocity) ** 2)
        J = np.hstack([data.ddq_dq, data.ddq_dv - Minv * dF[None, :]])
        val = float(np.linalg.norm(J, 2))
        if val > best[0]:
            best = (val, q, v, u)
    return LipschitzEstimate(best[0], best[1], best[2], best[3], int(samples))


# ---------------------------------------------------------------------------- controller gain


def place_controller(n: int, poles) -> np.ndarray:
    r"""Controller gain K of eq. (27) with prescribed poles of A + K.

    Only the last n rows of :math:`\hat{\mathscr U}_\kappa` reach the torque (eq. 28
    multiplies by :math:`B^+ = [0\; I_n]`), so the first block row of K cannot act;
    nsmo sets it to zero, K = [[0, 0], [K_{21}, K_{22}]], which makes the poles of
    A + K exactly those of the realized tracking loop
    :math:`\ddot\varsigma_q = K_{21}\varsigma_q + K_{22}\dot\varsigma_q`.

    Args:
        n: Number of joints.
        poles: Two poles for every joint, or an (n, 2) array; conjugate pairs allowed.
    """
    K = np.zeros((2 * n, 2 * n))
    for i, (_, a1, a0) in enumerate(_characteristic_polynomials(poles, n, 2, "controller")):
        # s² + a1 s + a0 = s² − K22 s − K21
        K[n + i, i], K[n + i, n + i] = -a0, -a1
    return K


# ---------------------------------------------------------------------------- recommended designs


def design_observer(robot, dt: float, *, bandwidth: float | None = None, phi_ratio: float = 0.002,
                    f_M: float = 20.0, f_m: float = 100.0, zeta: float = 0.1, switching: str = "sat",
                    boundary_layer: float | None = None, substeps: int = 1,
                    encoder_resolution: float = 2 * np.pi / 2**16, noise_std: float = 0.0) -> ObserverGains:
    r"""A recommended sliding mode observer for any robot, needing no control theory from the caller.

    The design (docs/reproduction.md has the measurements behind each choice):

    * **Φ = φ I small**, φ = ``phi_ratio`` · ω. The descriptor model (11) makes f_d a
      first-order process of rate Φ, so the linear part of the observer recovers the
      fraction :math:`1 - \phi L_2'/\omega^3 \approx 1 - 3\phi/\omega` of a constant
      disturbance (99.4 % here). With the paper's Φ = 36 I and L̄ it recovers 0.14 %
      and leaves everything to the switching term.
    * **Poles at −ω** (triple, per joint) by :func:`place_observer`: no overshoot on a
      disturbance step; half of a step is reached after ≈ 2.67/ω. Quantization noise of
      step Δ reaches f̂_d with a gain ~ω³, so ω is set by the encoder: 110 rad/s at
      2¹⁶ counts/rev (on the paper arm: half of a pulse reached in 22 ms, quiet τ̂_d noise
      0.025 N m, by ``benchmarks/observer_accuracy.py``),
      scaled by (Δ/Δ₁₆)^(−0.4) for other encoders and clipped to [60, 400] rad/s.
    * **The switching term of eq. (14)** with its gain from the disturbance bounds,
      :math:`\rho = f_M + \max|\lambda(\Phi^{-1})| f_m + \zeta` (large, since Φ is small:
      Φρ ≈ f_m is the rate at which it may move f̂_d), through a boundary layer
      (``"sat"``) of half-width ε = 4Δ on s = q̂ − q (H = I): inside the quantization band
      it is a linear gain, outside it restores like sgn. It shortens the detection
      latency and removes part of the remaining steady-state bias.

    Args:
        robot: The robot (its n is used).
        dt: Control period, s.
        bandwidth: ω in rad/s (default from the encoder resolution, see above).
        phi_ratio: φ/ω.
        f_M, f_m, zeta: Bounds of eq. (7) on |f_d| (rad/s²) and |ḟ_d| (rad/s³), and ζ of eq. (14).
        switching, boundary_layer, substeps: See :class:`ObserverGains`.
        encoder_resolution: Δ, rad per count (default 2¹⁶ counts per revolution).
        noise_std: Standard deviation of any other position noise, rad. The design uses the
            effective step max(Δ, √12 σ): the step whose quantization noise has that σ.

    Raises:
        DesignError: ω·dt > 0.5 (the sample rate cannot carry the bandwidth), or a bad bound.
    """
    n = robot.n
    if not dt > 0:
        raise InputError("dt", f"expected a positive control period, got {dt!r}")
    if not encoder_resolution > 0:
        raise InputError("encoder_resolution", f"expected a positive step in rad, got {encoder_resolution!r}")
    if not np.isfinite(noise_std) or noise_std < 0:
        raise InputError("noise_std", f"expected a non-negative noise level in rad, got {noise_std!r}")
    encoder_resolution = max(float(encoder_resolution), np.sqrt(12.0) * float(noise_std))
    if bandwidth is None:
        bandwidth = float(np.clip(110.0 * (encoder_resolution / (2 * np.pi / 2**16)) ** -0.4, 60.0, 400.0))
    w = float(bandwidth)
    if not w > 0 or w * dt > 0.5:
        raise DesignError(f"observer bandwidth {w:g} rad/s is not in (0, 0.5/dt = {0.5 / dt:g}]")
    for name, val in (("f_M", f_M), ("f_m", f_m), ("zeta", zeta), ("phi_ratio", phi_ratio)):
        if not np.isfinite(val) or val < 0 or (name == "phi_ratio" and val == 0):
            raise InputError(name, f"expected a finite {'positive' if name == 'phi_ratio' else 'non-negative'} number, got {val!r}")
    phi = phi_ratio * w
    desc = descriptor_form(n, phi)
    L = place_observer(desc, [-w, -w, -w])
    eps = 4 * encoder_resolution if boundary_layer is None else float(boundary_layer)
    rho = np.full(n, f_M + f_m / phi + zeta)                     # eq. (14)
    return ObserverGains(desc.Phi, L, np.eye(n), rho, switching, eps, substeps, f"recommended(w={w:g})").validate(n)


def design_controller(robot, observer: ObserverGains, *, poles: Sequence[float] = (-20.0, -40.0),
                      rho: float | Sequence[float] = 0.5, switching: str = "sat",
                      boundary_layer: float = 0.05, injection: str = "none") -> ControllerGains:
    r"""A recommended sliding mode controller (eqs. 24–30) for any robot.

    K by :func:`place_controller` (real poles, default −20 and −40 rad/s per joint,
    well below the observer's), G = I, and a switching term of magnitude ``rho``
    (rad/s²) with a boundary layer on ŝ (``boundary_layer`` in rad/s), so the torque
    does not chatter. ``rho`` replaces eq. (30)'s bound, which with realistic f_M, f_m
    is a torque larger than any protection threshold.
    """
    n = robot.n
    observer.validate(n)
    K = place_controller(n, poles)
    r = _diag(rho, n, "rho")
    return ControllerGains(K=K, G=np.eye(2 * n), L1=controller_injection_gain(observer, injection), rho=r,
                           switching=switching, boundary_layer=boundary_layer, name="recommended").validate(n)


# ---------------------------------------------------------------------------- report


def design_report(robot, observer: ObserverGains, controller: ControllerGains, *, lipschitz_samples: int = 1000,
                  lmi: bool = True) -> dict:
    """Everything ``nsmo design`` prints: gains, eigenvalues, the Appendix I LMI, γ certified and estimated.

    Returns a JSON-serializable dict (complex eigenvalues as [re, im] pairs).
    """
    n = robot.n
    desc = descriptor_form(n, observer.Phi, require_positive=False)
    poles = observer_poles(desc, observer.L)
    A, _, _ = state_space(n)
    hurwitz = bool(np.max(poles.real) < 0)
    out = {
        "robot": robot.name,
        "n": n,
        "observer": {
            "name": observer.name,
            "Phi": observer.Phi.tolist(),
            "L": observer.L.tolist(),
            "H": observer.H.tolist(),
            "rho": np.asarray(observer.rho).tolist(),
            "switching": observer.switching,
            "boundary_layer": observer.boundary_layer,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in poles],
            "hurwitz": hurwitz,
        },
        "controller": {
            "name": controller.name,
            "K": controller.K.tolist(),
            "rho": np.asarray(controller.rho).tolist(),
            "switching": controller.switching,
            "eigenvalues_A_plus_K": [[float(z.real), float(z.imag)] for z in np.linalg.eigvals(A + controller.K)],
        },
    }
    est = lipschitz_constant(robot, samples=lipschitz_samples)
    out["lipschitz"] = {"gamma_estimate": est.gamma, "samples": est.samples, "at_q": est.q.tolist(),
                        "at_v": est.v.tolist(), "at_u": est.u.tolist()}
    if hurwitz:
        out["theorem1"] = {"gamma_certified": certify_gamma(desc, observer.L)}
        out["theorem1"]["holds_for_estimate"] = bool(out["theorem1"]["gamma_certified"] > est.gamma)
        if lmi:
            r = appendix1_lmi(desc, observer.L)
            out["appendix1_lmi"] = {"eta": r.eta, "H": r.H.tolist(), "residual": r.residual,
                                    "relative_residual": r.relative_residual, "p33_min": r.p33_min,
                                    "status": r.status}
    return out
