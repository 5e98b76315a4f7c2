"""The recommended observer at any rate: the bandwidth the rate carries, and a boundary layer that stays quiet
when the plant differs from the model (rotor inertia and friction the URDF lacks)."""

import importlib.util
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import nsmo
from nsmo.design import RATE_CAP, design_observer

_spec = importlib.util.spec_from_file_location(
    "low_rate", Path(__file__).resolve().parents[2] / "benchmarks" / "low_rate.py")
low_rate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(low_rate)


@pytest.mark.parametrize("rate", [50, 100, 125, 500, 1000, 2000])
def test_the_rate_caps_the_bandwidth(paper_arm, rate):
    dt = 1.0 / rate
    g = design_observer(paper_arm, dt)
    assert g.bandwidth == min(110.0, RATE_CAP / dt)
    assert ("capped by the rate" in g.note) == (RATE_CAP / dt < 110.0)
    # the layer's gain Φρ/ε is at most half the observer's ω³, and never narrower than 4 counts
    assert g.Phi[0, 0] * g.rho[0] / g.boundary_layer <= 0.5 * g.bandwidth**3 * (1 + 1e-12)
    assert g.boundary_layer >= 4 * 2 * np.pi / 2**16


def test_an_explicit_bandwidth_the_rate_cannot_carry_is_refused(paper_arm):
    design_observer(paper_arm, 0.01, bandwidth=100.0)                 # ω·dt = 1: allowed
    with pytest.raises(nsmo.DesignError, match=r"bandwidth 110 rad/s is not in \(0, 1/dt = 100\] for dt = 0.01 s"):
        design_observer(paper_arm, 0.01, bandwidth=110.0)


def test_at_100_hz_the_paper_arm_meets_the_targets():
    r = low_rate.evaluate("paper_2dof", 0.01, design_observer(nsmo.load_robot("paper_2dof"), 0.01))
    assert r["steady_state_error_pct"] <= 2.0
    assert r["half_pulse_latency_ms"] <= 60.0


def test_at_50_hz_model_error_does_not_make_tau_d_ring(ur5):
    """UR5 plant with rotor inertia and friction the model lacks: the sized layer follows the missing torque
    within 3 N m; the old 4-count layer (switching gain 10x the observer's) rings by more than 15 N m."""
    plant = nsmo.load_robot("ur5", **low_rate.UR5_PLANT)
    g = design_observer(ur5, 0.02)
    now = low_rate.evaluate("ur5", 0.02, g, plant)
    old = low_rate.evaluate("ur5", 0.02, replace(g, boundary_layer=4 * 2 * np.pi / 2**16), plant)
    assert now["quiet_err_max_Nm"] < 3.0
    assert old["quiet_err_max_Nm"] > 15.0


def test_the_docs_table_is_the_committed_run():
    import json

    root = Path(__file__).resolve().parents[2]
    rows = json.loads((root / "benchmarks" / "results" / "low_rate.json").read_text())["rows"]
    assert low_rate.markdown(rows) in (root / "docs" / "benchmarks.md").read_text()
    fresh = low_rate.evaluate("paper_2dof", 0.01, design_observer(nsmo.load_robot("paper_2dof"), 0.01))
    committed = next(r for r in rows if r["robot"] == "paper_2dof" and r["rate_hz"] == 100)
    for key in ("steady_state_error_pct", "quiet_std_Nm", "half_pulse_latency_ms"):
        assert fresh[key] == pytest.approx(committed[key], rel=1e-6, abs=1e-9)
