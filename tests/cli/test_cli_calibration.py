"""`nsmo` commands of detect/ run end to end (moved from tests/detect/test_calibration.py)."""

import numpy as np
import pytest
import nsmo


def test_nsmo_calibrate_writes_a_centred_band_that_the_loaders_read(tmp_path, capsys):
    """`nsmo calibrate` on contact-free logs of the paper arm with a friction its model lacks: it writes a [protection]
    table with the band's centre (with --centre; none without) that ProtectionParams.from_toml reads, a JSON report,
    and the false alarms on a held-out log (0 s)."""
    import json

    from nsmo.cli import main
    from nsmo.io import write_csv
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    names = nsmo.load_robot("paper_2dof").joint_names
    paths = []
    for i, duration in enumerate((8.0, 6.0)):
        sc = load_scenario("paper-2dof")
        sc = sc.replace(events=(), duration=duration)
        paths.append(write_csv(run_log(run_scenario(sc, protected=False), names), tmp_path / f"free{i}.csv"))
    out = tmp_path / "th.toml"
    assert main(["calibrate", str(paths[0]), "--robot", "paper_2dof", "--out", str(out), "--validate", str(paths[1]),
                 "--counts", "65536", "--bandwidth", "200", "--centre"]) == 0
    text = capsys.readouterr().out
    assert "b_0" in text and "false alarms 0.000 s (static), 0.000 s (dynamic)" in text
    pp = nsmo.ProtectionParams.from_toml(out, n=2)
    assert pp.dynamic and np.all(np.isfinite(pp.tau_cap)) and np.all(pp.tau_cap >= pp.tau_s)
    report = json.loads(out.with_suffix(".json").read_text())
    assert set(report["dynamic"]) >= {"tau_s", "c_v", "tau_cap", "b_0", "b_c", "b_v", "b_velocity", "b_vmax"}
    est_dir = tmp_path / "est"                                                # nsmo estimate reads and records the band
    assert main(["estimate", str(paths[1]), "--robot", "paper_2dof", "--thresholds", str(out), "--out", str(est_dir),
                 "--counts", "65536", "--bandwidth", "200", "--no-html"]) == 0
    summary = json.loads((est_dir / "summary.json").read_text())
    assert summary["flagged_s"] == 0.0 and summary["b_c"] == pytest.approx(pp.b_c.tolist())
    assert summary["tau_cap"] == pytest.approx(pp.tau_cap.tolist())
    saved = np.load(est_dir / "estimate.npz")
    assert saved["threshold"].shape == saved["centre"].shape == (len(saved["t"]), 2) and saved["centre"].any()
    assert main(["calibrate", str(paths[0]), "--robot", "paper_2dof", "--out", str(out)]) == 0
    assert not nsmo.ProtectionParams.from_toml(out, n=2).b_0.any()


def test_nsmo_calibrate_change_fits_the_change_detector_on_logs_that_rest(tmp_path, capsys):
    """`nsmo calibrate --change` on a contact-free log that holds, moves and holds again writes tau_c (below the
    absolute band) and the baseline's time constant, which ProtectionParams reads back; on logs that never rest it
    says so (exit 2)."""
    from nsmo.cli import main
    from nsmo.io import write_csv
    from nsmo.report.experiment import run_log
    from nsmo.sim import Reference, load_scenario, run_scenario

    names = nsmo.load_robot("paper_2dof").joint_names
    sc = load_scenario("paper-2dof")
    p0, p1 = np.array([0.0, 0.0]), np.array([0.6, -0.4])
    ref = Reference("waypoints", times=np.array([0.0, 3.0, 5.0, 9.0]), positions=np.array([p0, p0, p1, p1]))
    sc = sc.replace(events=(), duration=9.0, reference=ref, q0=p0)
    log = write_csv(run_log(run_scenario(sc, protected=False), names), tmp_path / "hold.csv")
    out = tmp_path / "th.toml"
    assert main(["calibrate", str(log), "--robot", "paper_2dof", "--out", str(out), "--counts", "65536",
                 "--bandwidth", "200", "--static", "--change", "--allow-contacts"]) == 0   # the breakaway at 3 s
    pp = nsmo.ProtectionParams.from_toml(out, n=2)
    assert pp.change and np.all(pp.tau_c < pp.tau_s) and pp.baseline_time == 1.0
    from nsmo.detect.calibration import CHANGE_FLOOR

    assert np.all(pp.tau_c >= CHANGE_FLOOR * pp.tau_s * (1 - 1e-9))                 # calibration's floor
    moving = tmp_path / "moving.csv"
    write_csv(run_log(run_scenario(load_scenario("paper-2dof").replace(events=(), duration=7.0), protected=False),
                      names), moving)
    assert main(["calibrate", str(moving), "--robot", "paper_2dof", "--out", str(tmp_path / "m.toml"),
                 "--change"]) == 2
    assert "never rest" in capsys.readouterr().err
