"""Gain records and the paper's presets (nsmo/design/gains.py), the switching functions' codes."""

import numpy as np
import pytest

import nsmo
from nsmo.design import (
    ControllerGains,
    ObserverGains,
    check_observer,
    controller_injection_gain,
    descriptor_form,
    design_controller,
    design_observer,
    observer_poles,
)


def test_paper_gains_eigenvalues():
    g = ObserverGains.paper()
    d = descriptor_form(2, g.Phi)
    ev = observer_poles(d, g.L)
    np.testing.assert_allclose(np.sort(ev.real), [-72.23, -72.23, -72.17, -72.17, -36.2, -36.2], atol=0.01)
    assert np.max(np.abs(ev.imag)) < 1e-6
    # As printed (Φ = −36 I) the same L̄ gives an unstable error matrix: an eigenvalue near +36.
    gp = ObserverGains.paper(as_printed=True)
    dp = descriptor_form(2, gp.Phi, require_positive=False)
    evp = observer_poles(dp, gp.L)
    assert np.max(evp.real) == pytest.approx(35.98, abs=0.01)
    with pytest.raises(nsmo.DesignError, match=r"not Hurwitz.*eigenvalues: .*35\.98"):
        check_observer(dp, gp.L)


def test_paper_controller_gain_realized_poles():
    K = np.array(ControllerGains.paper().K)
    # Only the last block row reaches u: ς̈ = K21 ς + K22 ς̇.
    for i, poles in enumerate([(-50.0, -12.6), (-98.0, -45.0)]):
        realized = np.roots([1.0, -K[2 + i, 2 + i], -K[2 + i, i]])
        np.testing.assert_allclose(np.sort(realized.real), np.sort(poles), atol=1e-9)


def test_paper_controller_switching_magnitude():
    c = ControllerGains.paper()
    np.testing.assert_allclose(c.rho, 40.01)  # eq. (30): 10 + 30 + 0.01 rad/s²
    assert c.sign30 == 1.0 and ControllerGains.paper(as_printed_sign=True).sign30 == -1.0


def test_injection_gain_variants():
    g = ObserverGains.paper()
    np.testing.assert_array_equal(controller_injection_gain(g, "printed"), g.L[:4])
    eff = controller_injection_gain(g, "effective")
    np.testing.assert_allclose(eff[2, 0], 5241.8 - 262.1 / 36.0)
    np.testing.assert_array_equal(controller_injection_gain(g, "none"), 0.0)
    with pytest.raises(nsmo.InputError, match="injection"):
        controller_injection_gain(g, "all")


def test_gain_validation_errors(paper_arm, panda):
    g = ObserverGains.paper()
    with pytest.raises(nsmo.InputError, match=r"gains.Phi: expected shape \(7, 7\) for a 7-joint robot"):
        g.validate(7)
    c = design_controller(paper_arm, design_observer(paper_arm, 1e-3))
    with pytest.raises(nsmo.InputError, match=r"gains.K: expected shape \(14, 14\)"):
        c.validate(7)
    bad = ControllerGains(K=np.zeros((4, 4)), G=np.eye(4), L1=np.zeros((4, 2)), rho=np.zeros(2))
    with pytest.raises(nsmo.DesignError, match="A \\+ K is not Hurwitz"):
        bad.validate(2)


def test_switching_choice_is_checked():
    from dataclasses import replace

    g = ObserverGains.paper()
    with pytest.raises(nsmo.ConfigError, match="key 'switching' = 'bang'"):
        replace(g, switching="bang").validate(2)
    with pytest.raises(nsmo.ConfigError, match="key 'boundary_layer' = 0.0: expected a positive width"):
        replace(g, switching="sat", boundary_layer=0.0).validate(2)
    replace(g, switching="sign", boundary_layer=0.0).validate(2)   # sign needs no layer


def test_paper_controller_gain_is_the_printed_K():
    """Section IV's K, entry by entry (x = [q1, q2, q̇1, q̇2]): K = [[−50, 0, 0, 0], [0, −50, 0, 0],
    [−630, 0, −62.6, 0], [0, −4410, 0, −143]]."""
    K = ControllerGains.paper(ObserverGains.paper()).K
    np.testing.assert_array_equal(K, [[-50, 0, 0, 0], [0, -50, 0, 0], [-630, 0, -62.6, 0], [0, -4410, 0, -143]])


def test_gain_records_refuse_wrong_shapes_by_name():
    g = ObserverGains.paper()
    for field, bad, match in (("rho", np.ones(3), r"gains.rho: expected 2 non-negative"),
                              ("rho", -np.ones(2), r"gains.rho: expected 2 non-negative"),
                              ("L", np.ones((4, 2)), r"gains.L: expected shape \(6, 2\)")):
        import dataclasses

        with pytest.raises(nsmo.InputError, match=match):
            dataclasses.replace(g, **{field: bad}).validate(2)
    for bad in (np.eye(1), np.eye(3), np.ones(3)):
        with pytest.raises(nsmo.InputError, match=r"Phi: expected a scalar, 2 diagonal entries or an 2x2 matrix"):
            descriptor_form(2, bad)
    with pytest.raises(nsmo.InputError, match=r"L: expected the observer gain of shape \(6, 2\), got \(4, 2\)"):
        descriptor_form(2, 36.0).error_matrix(np.ones((4, 2)))


def test_controller_gains_checks_and_paper_gain_names():
    import dataclasses

    og = ObserverGains.paper()
    cg = ControllerGains.paper(og)
    for field, bad, match in (("G", -np.eye(4), "G must be positive definite|positive definite"),
                              ("K", np.zeros((5, 5)), r"K.*\(4, 4\)"), ("L1", np.zeros((5, 2)), r"L1.*\(4, 2\)")):
        with pytest.raises((nsmo.DesignError, nsmo.InputError), match=match):
            dataclasses.replace(cg, **{field: bad}).validate(2)
    assert ObserverGains.paper().name == "paper" and ObserverGains.paper(switching="sat").name == "paper/sat"
    assert ObserverGains.paper(as_printed=True, switching="tanh").name == "paper-as-printed/tanh"


def test_switching_code_checks_its_arguments():
    from nsmo.switching import switching_code

    assert switching_code("sign", 0.0) == (0, 1.0) and switching_code("tanh", 0.25) == (2, 4.0)
    for layer in (0.0, -1e-3, -2.0, np.inf, np.nan):
        with pytest.raises(nsmo.ConfigError, match="boundary_layer"):
            switching_code("sat", layer)
    with pytest.raises(nsmo.ConfigError, match="expected one of 'sign', 'sat', 'tanh'"):
        switching_code("relay", 0.1)
