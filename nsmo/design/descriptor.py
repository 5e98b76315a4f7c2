r"""The descriptor form of the robot model (paper eqs. 3, 8–11).

With :math:`x = [q; \dot q]` and the decoupled disturbance :math:`f_d = M^{-1}\tau_d`
(eq. 6), the robot is (eq. 8)

.. math::

    \dot x = A x + B g(x, u) + B_f f_d, \qquad y = C x,

    A = \begin{bmatrix} 0 & I_n \\ 0 & 0 \end{bmatrix},\;
    B = B_f = \begin{bmatrix} 0 \\ I_n \end{bmatrix},\;
    C = \begin{bmatrix} I_n & 0 \end{bmatrix},

and, with the auxiliary variable :math:`\bar f = f_d + \Phi^{-1}\dot f_d` (eq. 10),
the augmented state :math:`\bar x = [q; \dot q; f_d] \in \mathbb R^{3n}` obeys (eq. 11)

.. math::

    \bar E \dot{\bar x} = \bar A \bar x + \bar B g(x, u) + \bar B_f \bar f, \qquad y = \bar C \bar x,

    \bar E = \begin{bmatrix} I_{2n} & B_f\Phi^{-1} \\ 0 & I_n \end{bmatrix},\;
    \bar A = \begin{bmatrix} A & 0 \\ 0 & -\Phi \end{bmatrix},\;
    \bar B = \begin{bmatrix} B \\ 0 \end{bmatrix},\;
    \bar B_f = \begin{bmatrix} B_f \\ \Phi \end{bmatrix},\;
    \bar C = \begin{bmatrix} C & 0 \end{bmatrix}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DesignError, InputError

__all__ = ["Descriptor", "descriptor_form", "state_space"]


def state_space(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (2n x 2n), B = B_f (2n x n) and C (n x 2n) of eqs. (3) and (8)."""
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise InputError("n", f"expected a positive number of joints, got {n!r}")
    I, Z = np.eye(n), np.zeros((n, n))
    A = np.block([[Z, I], [Z, Z]])
    B = np.vstack([Z, I])
    C = np.hstack([I, Z])
    return A, B, C


@dataclass(frozen=True)
class Descriptor:
    """The matrices of eq. (11) for n joints and a scaling matrix Φ.

    Attributes:
        n: Number of joints.
        Phi: The scaling matrix Φ (n x n).
        A, B, Bf, C: The matrices of eq. (8) (2n x 2n, 2n x n, 2n x n, n x 2n).
        E_bar, A_bar, B_bar, Bf_bar, C_bar: The matrices of eq. (11)
            (3n x 3n, 3n x 3n, 3n x n, 3n x n, n x 3n).
    """

    n: int
    Phi: np.ndarray
    A: np.ndarray
    B: np.ndarray
    Bf: np.ndarray
    C: np.ndarray
    E_bar: np.ndarray
    A_bar: np.ndarray
    B_bar: np.ndarray
    Bf_bar: np.ndarray
    C_bar: np.ndarray

    @property
    def E_inv(self) -> np.ndarray:
        r""":math:`\bar E^{-1} = [[I_{2n}, -B_f\Phi^{-1}], [0, I_n]]` (exact, no inversion)."""
        n = self.n
        Einv = np.eye(3 * n)
        Einv[: 2 * n, 2 * n:] = -self.Bf @ np.linalg.inv(self.Phi)
        return Einv

    def error_matrix(self, L: np.ndarray) -> np.ndarray:
        r"""The observer error matrix :math:`\bar E^{-1}(\bar A - \bar L \bar C)` (Lemma 1, eq. 13)."""
        L = np.asarray(L, dtype=float)
        if L.shape != (3 * self.n, self.n):
            raise InputError("L", f"expected the observer gain of shape ({3 * self.n}, {self.n}), got {L.shape}")
        return self.E_inv @ (self.A_bar - L @ self.C_bar)


def descriptor_form(n: int, Phi, *, require_positive: bool = True) -> Descriptor:
    """Build the descriptor matrices of eq. (11).

    Args:
        n: Number of joints.
        Phi: Φ as a scalar (Φ = phi I), a length-n vector (diagonal) or an n x n matrix.
        require_positive: Refuse a Φ that is not positive definite, as eq. (10) asks
            (``False`` lets the paper's printed Φ = −36 I be examined).

    Raises:
        DesignError: Φ singular (eq. 10 needs Φ⁻¹) or, with ``require_positive``, not positive definite.
        InputError: Φ of the wrong size or not finite.
    """
    A, B, C = state_space(n)
    Phi = np.asarray(Phi, dtype=float)
    if Phi.ndim == 0:
        Phi = float(Phi) * np.eye(n)
    elif Phi.ndim == 1:
        if Phi.shape != (n,):
            raise InputError("Phi", f"expected a scalar, {n} diagonal entries or an {n}x{n} matrix, got shape {Phi.shape}")
        Phi = np.diag(Phi)
    if Phi.shape != (n, n):
        raise InputError("Phi", f"expected a scalar, {n} diagonal entries or an {n}x{n} matrix, got shape {Phi.shape}")
    if not np.isfinite(Phi).all():
        raise InputError("Phi", "contains NaN or inf")
    eig = np.linalg.eigvals(Phi)
    if np.min(np.abs(eig)) < 1e-12:
        raise DesignError("Phi is singular; eq. (10) needs its inverse", eigenvalues=eig)
    if require_positive and (np.min(np.linalg.eigvalsh(0.5 * (Phi + Phi.T))) <= 0 or np.max(np.abs(Phi - Phi.T)) > 0):
        raise DesignError("Phi must be symmetric positive definite (eq. 10: Phi > 0)", eigenvalues=eig)
    Bf = B
    Zn = np.zeros((n, n))
    E_bar = np.block([[np.eye(2 * n), Bf @ np.linalg.inv(Phi)], [np.zeros((n, 2 * n)), np.eye(n)]])
    A_bar = np.block([[A, np.zeros((2 * n, n))], [np.zeros((n, 2 * n)), -Phi]])
    B_bar = np.vstack([B, Zn])
    Bf_bar = np.vstack([Bf, Phi])
    C_bar = np.hstack([C, Zn])
    return Descriptor(n, Phi, A, B, Bf, C, E_bar, A_bar, B_bar, Bf_bar, C_bar)
