"""The helpers the pipeline shares (nsmo._numba, nsmo._cache): the switching function σ of eqs. (14) and (30), the
finiteness test, a kernel's entry point, the kernels' cache folder."""

import math
from pathlib import Path

import numpy as np
import pytest

from nsmo._numba import all_finite, entry_point, njit, once, sigma


@njit
def _axpy(a, x, y):
    for i in range(x.shape[0]):
        y[i] += a * x[i]
    return y[0]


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


def test_an_entry_point_computes_what_the_dispatcher_does_and_falls_back_to_it():
    """The compiled function for the example's types gives the dispatcher's result; a strided example gets code for
    any strides (it reads the right entries); something that is not a numba dispatcher is handed back as it is."""
    x, y = np.array([1.0, 2.0, 3.0]), np.array([10.0, 20.0, 30.0])
    f = entry_point(_axpy, 2.0, x, y.copy())
    assert f is not _axpy and f(2.0, x, y.copy()) == _axpy(2.0, x, y.copy()) == 12.0
    strided = np.arange(6.0)[::2]                       # 0, 2, 4
    g = entry_point(_axpy, 1.0, strided, y.copy())
    out = y.copy()
    g(1.0, strided, out)
    assert out.tolist() == [10.0, 22.0, 34.0]

    def plain(a):
        return a

    assert entry_point(plain, 1.0) is plain


def test_the_kernels_cache_folder_follows_their_sources(tmp_path, monkeypatch):
    """One folder per version of the kernels' sources: a changed _kernels.py anywhere in the package moves it (numba
    would not see a changed callee in another file)."""
    import shutil

    import nsmo
    from nsmo import _cache

    pkg = tmp_path / "nsmo"
    shutil.copytree(Path(nsmo.__file__).parent, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    before = _cache.kernels_tag()
    monkeypatch.setattr(_cache, "__file__", str(pkg / "_cache.py"))
    assert _cache.kernels_tag() == before               # the same sources, the same folder
    (pkg / "detect" / "_kernels.py").write_text((pkg / "detect" / "_kernels.py").read_text() + "\n# changed\n")
    assert _cache.kernels_tag() != before
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    _cache.set_numba_cache_dir()
    import os

    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "cache" / "nsmo" / "numba" / _cache.kernels_tag())
