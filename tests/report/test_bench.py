"""`nsmo bench`: the JSON it writes has the documented keys (timings are not asserted: benchmarks are not tests)."""


import numpy as np

import nsmo.report.bench as bench


def test_quality_rows_on_a_short_run():
    rows = bench.quality(encoders=(2**16,), noise_std=1e-4, momentum_gains=(50.0,), duration=6.0)
    assert {r["observer"] for r in rows} >= {"SMO paper preset", "momentum K=50"}
    assert {r["noise_std_rad"] for r in rows} == {0.0, 1e-4}
    clean = {(r["observer"], r["metric"]): r["value"] for r in rows if r["noise_std_rad"] == 0.0}
    # Both fairly tuned observers see the rope (t2) and the ball (t4) of the first 6 s, without false alarms.
    for obs in ("momentum K=50", "SMO recommended(w=200)"):
        assert clean[(obs, "latency_ms:t2 rope pull")] is not None and clean[(obs, "latency_ms:t2 rope pull")] > 0
        assert 0 < clean[(obs, "latency_ms:t4 ball hit")] <= 30
        assert clean[(obs, "false_alarm_s")] == 0.0
    # The paper's gains chatter above the thresholds.
    assert clean[("SMO paper preset", "false_alarm_s")] > 2.0
    assert np.isfinite(clean[("SMO paper preset", "quiet_std_Nm")])
