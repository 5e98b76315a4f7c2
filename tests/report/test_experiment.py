"""Whole runs: output files and metrics schema, the paper's experiment, and the 7-joint scenario."""


import pytest

from nsmo.report.experiment import experiment_metrics
from nsmo.sim import run_experiment
from nsmo.sim import load_scenario
from _shared import check_schema


@pytest.fixture(scope="module")
def paper_metrics():
    sc = load_scenario("paper-2dof")
    return experiment_metrics(sc, run_experiment(sc))


def test_paper_experiment_detects_and_protects(paper_metrics):
    m = paper_metrics
    check_schema(m)
    P, U = m["runs"]["protected"], m["runs"]["unprotected"]
    assert [e["kind"] for e in P["events"]] == ["rope", "ball", "ball", "rope", "ball"]
    for e, eu in zip(P["events"], U["events"]):
        assert e["detected"], e["name"]
        assert e["latency_s"] <= (0.030 if e["kind"] == "ball" else 0.050), e["name"]
        assert e["label"] == ("ball pushing" if e["kind"] == "ball" else "rope pulling"), e["name"]
        # Each event is sized near the threshold: 1.5 to 4 times tau_s on the most loaded joint, unprotected.
        assert 1.5 <= eu["peak_ratio_to_tau_s"] <= 4.0, e["name"]
        if e["kind"] == "rope":
            assert e["peak_force_N"] <= 0.5 * eu["peak_force_N"], e["name"]
        else:
            assert e["peak_force_N"] <= eu["peak_force_N"] * (1 + 1e-9), e["name"]
    assert P["false_alarm_s"] <= 0.05
    # Estimation quality while it all happens.
    assert max(P["rms"]["v"]) < 0.02
    assert max(P["tracking_rms_weak"]) < 0.005


def test_seven_joint_scenario_detects_its_events():
    sc = load_scenario("panda-rope-ball")
    metrics = experiment_metrics(sc, run_experiment(sc))
    P = metrics["runs"]["protected"]
    assert len(metrics["tau_s"]) == 7
    assert all(e["detected"] for e in P["events"])
    assert [e["label"] for e in P["events"]] == ["rope pulling", "ball pushing"]
    assert P["false_alarm_s"] <= 0.05


