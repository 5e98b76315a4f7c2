"""Descriptor form (eqs. 8–11) written out by hand for n = 1, 2, 3."""

import numpy as np
import pytest

import nsmo
from nsmo.design import descriptor_form, state_space


def test_n1_written_out():
    phi = 4.0
    d = descriptor_form(1, phi)
    np.testing.assert_array_equal(d.A, [[0, 1], [0, 0]])
    np.testing.assert_array_equal(d.B, [[0], [1]])
    np.testing.assert_array_equal(d.C, [[1, 0]])
    np.testing.assert_array_equal(d.E_bar, [[1, 0, 0], [0, 1, 1 / phi], [0, 0, 1]])
    np.testing.assert_array_equal(d.A_bar, [[0, 1, 0], [0, 0, 0], [0, 0, -phi]])
    np.testing.assert_array_equal(d.B_bar, [[0], [1], [0]])
    np.testing.assert_array_equal(d.Bf_bar, [[0], [1], [phi]])
    np.testing.assert_array_equal(d.C_bar, [[1, 0, 0]])


@pytest.mark.parametrize("n", [2, 3])
def test_blocks_written_out(n):
    phis = np.arange(1.0, n + 1) * 3.0
    d = descriptor_form(n, phis)
    I, Z = np.eye(n), np.zeros((n, n))
    Pinv = np.diag(1 / phis)
    E = np.block([[I, Z, Z], [Z, I, Pinv], [Z, Z, I]])
    A = np.block([[Z, I, Z], [Z, Z, Z], [Z, Z, -np.diag(phis)]])
    np.testing.assert_array_equal(d.E_bar, E)
    np.testing.assert_array_equal(d.A_bar, A)
    np.testing.assert_array_equal(d.B_bar, np.vstack([Z, I, Z]))
    np.testing.assert_array_equal(d.Bf_bar, np.vstack([Z, I, np.diag(phis)]))
    np.testing.assert_array_equal(d.C_bar, np.hstack([I, Z, Z]))
    assert d.E_bar.shape == (3 * n, 3 * n) and d.B_bar.shape == (3 * n, n) and d.C_bar.shape == (n, 3 * n)
    np.testing.assert_allclose(d.E_inv @ d.E_bar, np.eye(3 * n), atol=1e-15)


def test_descriptor_reproduces_eq8(rng):
    """Ē x̄̇ = Ā x̄ + B̄ g + B̄_f f̄ holds for x̄̇ from eq. (8) and f̄ = f_d + Φ⁻¹ ḟ_d (eq. 10)."""
    n = 3
    phis = np.array([2.0, 5.0, 7.0])
    d = descriptor_form(n, phis)
    x, g, f, fdot = rng.normal(size=2 * n), rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    xdot = d.A @ x + d.B @ g + d.Bf @ f
    xbar, xbar_dot = np.concatenate([x, f]), np.concatenate([xdot, fdot])
    fbar = f + fdot / phis
    np.testing.assert_allclose(d.E_bar @ xbar_dot, d.A_bar @ xbar + d.B_bar @ g + d.Bf_bar @ fbar, atol=1e-12)


def test_bad_phi():
    with pytest.raises(nsmo.DesignError, match="positive definite"):
        descriptor_form(2, -36.0)
    assert descriptor_form(2, -36.0, require_positive=False).Phi[0, 0] == -36.0
    with pytest.raises(nsmo.DesignError, match="singular"):
        descriptor_form(2, [1.0, 0.0], require_positive=False)
    with pytest.raises(nsmo.InputError, match=r"Phi: expected a scalar, 2 diagonal entries"):
        descriptor_form(2, [1.0, 2.0, 3.0])
    with pytest.raises(nsmo.InputError, match="n: expected a positive number of joints"):
        state_space(0)
