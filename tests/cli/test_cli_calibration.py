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
