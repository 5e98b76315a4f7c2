"""`nsmo` commands of detect/ run end to end (moved from tests/detect/test_offline.py)."""

import json
import numpy as np
import pytest
from nsmo.cli import main


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "paper"
    assert main(["run", "paper-2dof", "--duration", "6", "--out", str(out), "--csv", "--no-html"]) == 0
    return out


def test_estimate_of_a_runs_log_reproduces_its_tau_d_hat(short_run, tmp_path, capsys):
    est_dir = tmp_path / "est"
    assert main(["estimate", str(short_run / "log.csv"), "--robot", "paper_2dof", "--out", str(est_dir),
                 "--gains", str(short_run / "gains.json"), "--tau-s", "0.9,1.9", "--no-html"]) == 0
    run = np.load(short_run / "log.npz")
    est = np.load(est_dir / "estimate.npz")
    np.testing.assert_allclose(est["tau_d_hat"], run["protected/tau_d_hat"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(est["flags"], run["protected/flags"])
    assert np.all(est["threshold"] == [0.9, 1.9]) and not est["centre"].any()     # static: constant, about zero
    summary = json.loads((est_dir / "summary.json").read_text())
    assert summary["rate_hz"] == pytest.approx(1000.0) and summary["tau_s"] == [0.9, 1.9]
    assert summary["observer"]["bandwidth_rad_s"] == 200.0
    starts = [r["start"] for r in summary["flagged_intervals"]]
    assert any(1.5 < s < 1.6 for s in starts) and any(5.0 < s < 5.1 for s in starts)   # the t2 rope, the t4 ball
    header = (est_dir / "estimate.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["t", "q_hat.joint1", "q_hat.joint2"] and header[-1] == "flag.joint2"
    # the run's own log.npz reads as a log too
    assert main(["estimate", str(short_run / "log.npz"), "--robot", "paper_2dof", "--out", str(tmp_path / "e2"),
                 "--gains", str(short_run / "gains.json"), "--no-html"]) == 0
    np.testing.assert_allclose(np.load(tmp_path / "e2" / "estimate.npz")["tau_d_hat"], run["protected/tau_d_hat"],
                               rtol=0, atol=1e-9)


def test_bad_input_exits_2_and_writes_nothing(short_run, tmp_path, capsys):
    out = tmp_path / "never"
    cases = [
        (["--robot", "ur5"], "are not in the log"),
        (["--robot", "paper_2dof", "--tau-s", "0,1"], "--tau-s 0,1"),
        (["--robot", "paper_2dof", "--bandwidth", "5000"], "observer bandwidth 5000 rad/s is not in"),
        (["--robot", "paper_2dof", "--gains", str(short_run / "metrics.json")], "unknown ObserverGains field"),
        (["--robot", "paper_2dof", "--drive-gain", "abc"], "--drive-gain 'abc'"),
    ]
    for extra, msg in cases:
        assert main(["estimate", str(short_run / "log.csv"), "--out", str(out), *extra]) == 2
        assert msg in capsys.readouterr().err
        assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".nsmo-")]
