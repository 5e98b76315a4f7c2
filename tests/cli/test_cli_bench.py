"""`nsmo` commands of report/ run end to end (moved from tests/report/test_bench.py)."""

import json
import nsmo.report.bench as bench
from nsmo.cli import main


def test_bench_json_keys(tmp_path, monkeypatch):
    real_speed = bench.speed
    monkeypatch.setattr(bench, "speed", lambda repeats=0: real_speed(robots=("paper_2dof", "ur5"), repeats=50))
    monkeypatch.setattr(bench, "realtime_factor", lambda: 12.5)
    monkeypatch.setattr(bench, "quality", lambda encoders=(): [
        {"observer": "x", "encoder_counts": 65536, "noise_std_rad": 0.0, "metric": "false_alarm_s", "value": 0.0}])
    out = tmp_path / "b.json"
    assert main(["bench", "--quick", "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    for robot in ("paper_2dof", "ur5"):
        for key in ("cycle_us", "cycle_p99_us", "cycle_reacting_us", "pinocchio_us", "ratio", "observer_us",
                    "controller_us", "momentum_observer_us", "public_path_us"):
            assert doc["speed"][robot][key] > 0
        assert doc["speed"][robot]["ratio"] == doc["speed"][robot]["cycle_us"] / doc["speed"][robot]["pinocchio_us"]
    assert doc["speed"]["paper_2dof"]["realtime_factor"] == 12.5
    assert doc["quality"][0]["metric"] == "false_alarm_s"
