r"""Pole placement for the observer (Lemma 1 / Appendix II, or prescribed poles) and the controller (eq. 27).

* :func:`lemma1_gain` — observer gain :math:`\bar L = \bar E \bar Q^{-1}\bar C^T` from the
  Lyapunov equation (44) (Lemma 1 / Appendix II);
* :func:`place_observer` — observer gain placing the poles of :math:`\bar E^{-1}(\bar A-\bar L\bar C)`;
* :func:`observer_poles` / :func:`check_observer` — those eigenvalues, and a Hurwitz check;
* :func:`place_controller` — the controller gain K with A + K Hurwitz (eq. 27).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..errors import DesignError, InputError
from .descriptor import Descriptor

__all__ = ["check_observer", "lemma1_gain", "observer_poles", "place_controller", "place_observer"]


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
