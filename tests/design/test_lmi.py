"""Appendix I's LMI, Theorem 1 as an LMI, the certified gamma (nsmo/design/lmi.py)."""

import numpy as np
import pytest

import nsmo
from nsmo.design import (
    ObserverGains,
    appendix1_lmi,
    certify_gamma,
    descriptor_form,
    place_observer,
    theorem1_feasible,
)


def test_appendix1_lmi_paper_case():
    g = ObserverGains.paper()
    d = descriptor_form(2, g.Phi)
    r = appendix1_lmi(d, g.L)
    assert r.status == "optimal"
    from nsmo.design.gains import PAPER_ETA

    assert r.eta < 1e-9 and PAPER_ETA == 6.6282e-11   # the paper's η: 6.6e-11
    assert r.relative_residual < 0.05        # (16) nearly holds ...
    assert r.p33_min < 1e-5 * np.linalg.norm(r.P, 2)  # ... because P̄'s f_d block is (nearly) singular
    assert np.min(np.linalg.eigvalsh(r.P)) > -1e-9
    assert abs(r.H[0, 1]) < 1e-6 * abs(r.H[0, 0]) + 1e-12  # diagonal, like the paper's H


def test_theorem1_certified_gamma_is_sharp():
    g = ObserverGains.paper()
    d = descriptor_form(2, g.Phi)
    gamma = certify_gamma(d, g.L)
    assert gamma == pytest.approx(36.25, abs=0.01)
    ok, P, _ = theorem1_feasible(d, g.L, 0.95 * gamma)
    assert ok and np.min(np.linalg.eigvalsh(P)) > 0
    assert not theorem1_feasible(d, g.L, 1.05 * gamma)[0]
    # The paper's choice γ = 100 is not certified for its own gains.
    from nsmo.design.gains import PAPER_GAMMA

    assert PAPER_GAMMA == 100.0 and not theorem1_feasible(d, g.L, PAPER_GAMMA)[0]


def test_hinf_norm_of_known_systems():
    """‖3/(s + 2)‖∞ = 1.5 (at ω = 0); a second-order ω²/(s² + 2ζωs + ω²) with ζ = 0.1 peaks at 1/(2ζ√(1 − ζ²))."""
    from nsmo.design.lmi import hinf_norm

    assert hinf_norm(np.array([[-2.0]]), np.array([[1.0]]), np.array([[3.0]])) == pytest.approx(1.5, rel=1e-5)
    w, z = 10.0, 0.1
    A = np.array([[0.0, 1.0], [-w**2, -2 * z * w]])
    peak = hinf_norm(A, np.array([[0.0], [w**2]]), np.array([[1.0, 0.0]]))
    assert peak == pytest.approx(1 / (2 * z * np.sqrt(1 - z**2)), rel=1e-5)


def test_theorem1_refuses_an_unstable_observer():
    """With the printed Φ = −36 I the error matrix has an eigenvalue near +36: no P ≻ 0 satisfies Theorem 1 for
    any γ (a negative definite P would, for the anti-stable part)."""
    g = ObserverGains.paper(as_printed=True)
    d = descriptor_form(2, g.Phi, require_positive=False)
    ok, P, _ = theorem1_feasible(d, g.L, 0.01)
    assert not ok and P is None


def test_certified_gamma_of_identical_decoupled_joints_is_one_joints():
    """With Φ = φ I and the same poles on every joint, the error dynamics are n copies of one joint's: Theorem 1's
    certified γ (1/‖T_x(sI − A_e)⁻¹B̄‖∞) is the same for 1 and 3 joints."""
    one, three = descriptor_form(1, 2.0), descriptor_form(3, 2.0)
    poles = [-30.0, -40.0, -50.0]
    g1, g3 = certify_gamma(one, place_observer(one, poles)), certify_gamma(three, place_observer(three, poles))
    assert g3 == pytest.approx(g1, rel=1e-5) and g1 > 1.0


def test_appendix1_lmi_holds_theorem1_at_gamma():
    """The Appendix I group includes Theorem 1 at γ: feasible below the certified γ (36.25 for the paper's gains),
    infeasible above it."""
    g = ObserverGains.paper()
    d = descriptor_form(2, g.Phi)
    assert appendix1_lmi(d, g.L, gamma=30.0).status.startswith("optimal")
    with pytest.raises(nsmo.DesignError, match="Appendix I LMI .* gamma = 40 is infeasible"):
        appendix1_lmi(d, g.L, gamma=40.0)


def test_lmis_on_three_joints():
    """Theorem 1 and the Appendix I group on a 3-joint descriptor (the 2-joint case hides 2n = 2**n = n + 2):
    feasible below the certified γ, and p33_min is the smallest eigenvalue of P̄'s f_d block."""
    d = descriptor_form(3, 2.0)
    L = place_observer(d, [-30.0, -40.0, -50.0])
    gamma = certify_gamma(d, L)
    ok, P, _ = theorem1_feasible(d, L, 0.9 * gamma)
    assert ok and P.shape == (9, 9)
    r = appendix1_lmi(d, L)
    assert r.p33_min == pytest.approx(float(np.min(np.linalg.eigvalsh(r.P[6:, 6:]))), rel=1e-9, abs=1e-15)
