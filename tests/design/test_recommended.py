"""The recommended designs and the design report (nsmo/design/recommended.py)."""

import numpy as np
import pytest

import nsmo
from nsmo.design import (
    ControllerGains,
    ObserverGains,
    check_observer,
    descriptor_form,
    design_controller,
    design_observer,
    state_space,
)


def test_design_observer_properties(paper_arm, panda):
    for robot in (paper_arm, panda):
        g = design_observer(robot, 1e-3)
        d = descriptor_form(robot.n, g.Phi)
        ev = check_observer(d, g.L)
        np.testing.assert_allclose(ev.real, -110.0, rtol=2e-3)  # triple pole, numerically split
        phi = g.Phi[0, 0]
        np.testing.assert_allclose(g.rho, 20.0 + 100.0 / phi + 0.1)  # eq. (14)
    with pytest.raises(nsmo.DesignError, match="bandwidth 1100"):
        design_observer(paper_arm, 1e-3, bandwidth=1100)
    # A 2^20-count encoder: ω = 110 · 16^0.4 rad/s.
    assert design_observer(paper_arm, 1e-3, encoder_resolution=2 * np.pi / 2**20).name == f"recommended(w={110 * 16**0.4:g})"


def test_design_report_includes_the_lmi_unless_told_not_to(paper_arm):
    from nsmo.design import design_report

    og = design_observer(paper_arm, 1e-3)
    cg = design_controller(paper_arm, og)
    assert "appendix1_lmi" in design_report(paper_arm, og, cg, lipschitz_samples=20)
    assert "appendix1_lmi" not in design_report(paper_arm, og, cg, lipschitz_samples=20, lmi=False)


def test_recommended_design_defaults_and_checks(paper_arm):
    """design_controller's default poles are −20 and −40 rad/s; design_observer takes any positive bandwidth the
    period carries, and names a bad dt or design parameter."""
    og = design_observer(paper_arm, 1e-3)
    ev = np.sort(np.linalg.eigvals(state_space(2)[0] + design_controller(paper_arm, og).K).real)
    np.testing.assert_allclose(ev, [-40, -40, -20, -20], atol=1e-9)
    assert design_observer(paper_arm, 1e-3, bandwidth=0.5).bandwidth == 0.5
    assert design_observer(paper_arm, 1e-3, zeta=0.0).rho[0] == pytest.approx(20.0 + 100.0 / (0.002 * 110))
    for kw, match in ((dict(dt=-1e-3), "dt"), (dict(dt=0.0), "dt"), (dict(f_M=-1.0), "f_M: expected a finite non-negative"),
                      (dict(phi_ratio=0.0), "phi_ratio: expected a finite positive"),
                      (dict(zeta=np.nan), "zeta: expected a finite non-negative")):
        kw = {"dt": 1e-3, **kw}
        with pytest.raises(nsmo.InputError, match=match):
            design_observer(paper_arm, kw.pop("dt"), **kw)


def test_design_report_of_the_printed_unstable_gains(paper_arm):
    """The paper's printed Φ = −36 I is reported (NOT Hurwitz, no certificate), not refused."""
    from nsmo.design import design_report

    og = ObserverGains.paper(as_printed=True)
    rep = design_report(paper_arm, og, ControllerGains.paper(og), lipschitz_samples=20, lmi=False)
    assert rep["observer"]["hurwitz"] is False and max(re for re, _ in rep["observer"]["eigenvalues"]) > 35
