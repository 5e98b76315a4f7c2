"""The helpers the pipeline shares (nsmo._numba): the switching function σ of eqs. (14) and (30), the finiteness test."""

import math

import numpy as np
import pytest

from nsmo._numba import all_finite, once, sigma


@pytest.mark.parametrize("z, sign, sat, tanh", [(0.3, 1.0, 0.3, math.tanh(0.3)), (-2.5, -1.0, -1.0, math.tanh(-2.5)),
                                               (0.0, 0.0, 0.0, 0.0), (7.0, 1.0, 1.0, math.tanh(7.0)),
                                               (-0.999, -1.0, -0.999, math.tanh(-0.999))])
def test_sigma_is_sign_sat_and_tanh(z, sign, sat, tanh):
    """σ: 0 sgn(z) (sgn 0 = 0), 1 sat(z) = clip(z, −1, 1), 2 tanh(z) — compiled, as the kernels call it."""
    assert sigma(0, z) == sign and sigma(1, z) == sat and sigma(2, z) == pytest.approx(tanh, rel=1e-15)


def test_all_finite_looks_at_every_entry_of_both_vectors():
    ok = np.array([0.0, 1e300, -1e300])
    assert all_finite(ok, ok)
    for bad in (np.nan, np.inf, -np.inf):
        for i in range(3):
            v = ok.copy()
            v[i] = bad
            assert not all_finite(v, ok) and not all_finite(ok, v)


def test_once_runs_the_body_on_the_first_call_only():
    calls = []

    @once
    def warm():
        calls.append(1)

    warm(), warm(), warm()
    assert calls == [1]


def test_import_nsmo_reaches_every_stage_on_use():
    """`import nsmo` alone gives `nsmo.io`, `nsmo.detect`, `nsmo.report.viz`, ... (the README calls them so), loaded
    when first used; an unknown name is still an AttributeError."""
    import subprocess
    import sys

    code = ("import sys, nsmo; assert 'nsmo.report.viz' not in sys.modules; "
            "print(nsmo.io.prepare_log.__name__, nsmo.detect.estimate_log.__name__, "
            "nsmo.report.viz.write_replay_html.__name__, nsmo.live.drive.__name__)\n"
            "try:\n    nsmo.no_such_stage\nexcept AttributeError as e:\n    print('refused', e)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.splitlines() == ["prepare_log estimate_log write_replay_html drive",
                                "refused module 'nsmo' has no attribute 'no_such_stage'"]
