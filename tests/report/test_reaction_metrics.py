"""reaction_metrics on a log whose figures are known by hand."""

from types import SimpleNamespace

import numpy as np
import pytest

from nsmo.report.metrics import reaction_metrics


def _log(protected=True):
    dt, m = 0.01, 100
    t = np.arange(m) * dt
    v = np.where(t < 0.5, 1.0, 0.0)[:, None]                 # 1 rad/s, at rest from 0.5 s
    q = np.minimum(t, 0.5)                                    # its integral
    force = np.zeros((m, 1))
    force[20:41, 0] = np.linspace(50.0, 250.0, 21)            # 160 N and more from sample 30 on
    tau_env = np.zeros((m, 1))
    tau_env[20:41, 0] = -10.0                                  # the obstacle pushes back: the arm does work on it
    flags = np.zeros((m, 1), dtype=bool)
    flags[25:45] = True
    mode = np.zeros(m, dtype=np.int8)
    mode[27:60] = 1
    S = dict(t=t, v=v, q=q[:, None], force=force, tau_env=tau_env, flags=flags, mode=mode)
    return SimpleNamespace(signals=S, protected=protected), dt


def test_reaction_figures_by_hand():
    log, dt = _log()
    r = reaction_metrics(log, 0, 20, 40, dt, point=lambda q: np.column_stack([q[:, 0], 0 * q[:, 0], 0 * q[:, 0]]))
    assert r["flag_s"] == pytest.approx(0.05)                  # onset 0.20 s, flag 0.25 s
    assert r["react_s"] == pytest.approx(0.07)
    assert r["rest_s"] == pytest.approx(0.30)                  # at rest from 0.50 s (and held for 20 ms)
    assert r["stop_distance_m"] == pytest.approx(0.25)         # 1 rad/s → 1 m/s from 0.25 s to 0.50 s
    assert r["above_limit_s"] == pytest.approx(0.11)           # samples 30..40 above 140 N
    assert r["energy_J"] == pytest.approx(10.0 * 21 * dt)      # −τ_envᵀ q̇ = 10 W over 21 samples


def test_an_unprotected_run_never_reacts():
    log, dt = _log(protected=False)
    assert reaction_metrics(log, 0, 20, 40, dt)["react_s"] is None
