"""Lemma 1, pole placement and the Hurwitz check (nsmo/design/placement.py)."""

import numpy as np
import pytest

import nsmo
from nsmo.design import (
    check_observer,
    descriptor_form,
    lemma1_gain,
    observer_poles,
    place_controller,
    place_observer,
    state_space,
)


def _sorted(ev):
    return np.sort_complex(np.round(ev, 6))


def test_lemma1_reproduces_printed_gain_with_relative_kappa():
    from nsmo.design.gains import PAPER_KAPPA, PAPER_L, PAPER_PHI

    assert (PAPER_KAPPA, PAPER_PHI, PAPER_L) == (0.1, 36.0, (144.6, 5241.8, 262.1))     # Section IV as printed
    d = descriptor_form(2, PAPER_PHI)
    L = lemma1_gain(d, PAPER_KAPPA, relative=True)  # κ = 36 + 0.1
    np.testing.assert_allclose(L[[0, 2, 4], 0], [144.6, 5241.8, 262.1], atol=0.05)
    np.testing.assert_allclose(L[[1, 3, 5], 0], 0.0, atol=1e-9)
    # Lemma 1's poles: −2κ (2n times) and −2κ + φ.
    ev = np.sort(observer_poles(d, L).real)
    np.testing.assert_allclose(ev, [-72.2, -72.2, -72.2, -72.2, -36.2, -36.2], atol=1e-4)


def test_lemma1_condition_43_fails_for_small_kappa():
    d = descriptor_form(2, 36.0)
    with pytest.raises(nsmo.DesignError, match=r"condition \(43\) fails for kappa = 0.1.*eigenvalues"):
        lemma1_gain(d, 0.1)
    d3 = descriptor_form(3, [1.0, 2.0, 3.0])
    ev = np.sort(observer_poles(d3, lemma1_gain(d3, 5.0)).real)
    np.testing.assert_allclose(ev, np.sort([-10] * 6 + [-9, -8, -7]), atol=1e-6)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_place_observer_hits_poles(n):
    d = descriptor_form(n, np.linspace(0.5, 3.0, n))
    poles = [-40.0, -50 + 20j, -50 - 20j]
    L = place_observer(d, poles)
    np.testing.assert_allclose(_sorted(observer_poles(d, L)), _sorted(np.tile(poles, n)), atol=1e-5)
    per_joint = np.array([[-10.0 * (i + 1), -20.0 * (i + 1), -30.0 * (i + 1)] for i in range(n)])
    L = place_observer(d, per_joint)
    np.testing.assert_allclose(np.sort(observer_poles(d, L).real), np.sort(per_joint.ravel()), rtol=1e-6)


def test_place_observer_bad_requests():
    d = descriptor_form(2, 1.0)
    with pytest.raises(nsmo.DesignError, match="left half-plane.*eigenvalues: -1, -2, 3"):
        place_observer(d, [-1.0, -2.0, 3.0])
    with pytest.raises(nsmo.DesignError, match="conjugate pairs"):
        place_observer(d, [-1.0, -2 + 1j, -3 - 1j])
    with pytest.raises(nsmo.InputError, match=r"poles: expected 3 poles or an \(2, 3\) array"):
        place_observer(d, [-1.0, -2.0])


def test_place_controller():
    A, _, _ = state_space(3)
    K = place_controller(3, [-10.0, -30.0])
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A + K).real), [-30] * 3 + [-10] * 3, atol=1e-6)
    np.testing.assert_array_equal(K[:3], 0.0)
    K = place_controller(2, [-5 + 2j, -5 - 2j])
    np.testing.assert_allclose(_sorted(np.linalg.eigvals(state_space(2)[0] + K)), _sorted([-5 + 2j, -5 - 2j] * 2), atol=1e-9)
    with pytest.raises(nsmo.DesignError, match="left half-plane"):
        place_controller(2, [-1.0, 0.5])


def test_check_observer_refuses_a_pole_at_zero_and_accepts_a_slow_one():
    d = descriptor_form(1, 1.0)
    with pytest.raises(nsmo.DesignError, match=r"not Hurwitz \(eigenvalues: -1, 0, 0\)"):
        check_observer(d, np.zeros((3, 1)))               # no injection: the poles 0, 0 and −Φ of Ē⁻¹Ā
    assert np.max(check_observer(d, place_observer(d, [-0.5, -1.0, -2.0])).real) == pytest.approx(-0.5)


def test_placement_refuses_misshapen_poles_and_lemma1_just_below_the_margin():
    d = descriptor_form(2, [1.0, 2.0])
    for poles in (np.full((2, 4), -3.0), np.full((3, 3), -3.0), [-1.0, -2.0]):
        with pytest.raises(nsmo.InputError, match=r"poles: expected 3 poles or an \(2, 3\) array"):
            place_observer(d, poles)
    with pytest.raises(nsmo.DesignError, match=r"condition \(43\) fails for kappa = 35.5"):
        lemma1_gain(descriptor_form(2, 36.0), 35.5)              # κ < max λ(Φ) = 36: an eigenvalue at +0.5
