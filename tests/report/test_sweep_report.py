"""Sweep reports: Wilson intervals, detection curves, the smallest force detected, false alarms per hour — on rows
whose answers are known."""


import numpy as np
import pytest

from nsmo.report.sweep import (detection_curves, false_alarms_per_hour, latency_table, report_text, smallest_detected,
                               wilson)


def test_wilson_interval_known_values():
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    lo, hi = wilson(57, 60)
    assert (lo, hi) == pytest.approx((0.8629, 0.9829), abs=1e-4)
    assert wilson(0, 0) == (0.0, 1.0)


def _rows():
    """Two links, forces 5/10/20 N, 20 runs each; link A detected 0, 19, 20 of 20 at 10 ms (and one at 80 ms: too
    late), link B 0, 10, 20; one failed run and one without contact, which count nowhere."""
    forces, frames, lat = [], [], []
    for frame, hits in (("A", (0, 19, 20)), ("B", (0, 10, 20))):
        for f, h in zip((5.0, 10.0, 20.0), hits):
            for i in range(20):
                forces.append(f)
                frames.append(frame)
                lat.append(0.01 if i < h else np.nan)
    lat[20] = 0.08                                        # link A, 10 N: detected, but after 50 ms
    m = len(forces)
    rows = {"index": np.arange(m + 2), "p.event.force": np.array(forces + [5.0, 5.0]),
            "p.event.frame": np.array(frames + ["A", "A"], dtype=object),
            "error": np.array([""] * m + ["ConfigError: x", ""], dtype=object),
            "contact_s": np.array([0.1] * (m + 1) + [0.0]), "quiet_s": np.full(m + 2, 1.8)}
    lat = np.array(lat + [np.nan, np.nan])
    rows["o.detected"] = np.isfinite(lat).astype(float)
    rows["o.latency_s"] = lat
    rows["o.false_alarm_s"] = np.where(np.arange(m + 2) < 3, 0.6, 0.0)
    rows["wall_s"] = np.ones(m + 2)
    for k in ("o.peak_ratio", "o.half_s", "o.rms_Nm"):
        rows[k] = np.full(m + 2, 0.1)
    return rows


def test_curves_and_smallest_force():
    rows = _rows()
    curves = detection_curves(rows)
    a10 = next(c for c in curves if c["group"] == "A" and c["magnitude"] == 10.0)
    assert (a10["runs"], a10["detected"]) == (20, 18)           # 19 flagged, one of them too late
    allc = [c for c in curves if c["group"] == "all"]
    assert [(c["runs"], c["detected"]) for c in allc] == [(40, 0), (40, 28), (40, 40)]
    best = smallest_detected(curves)["o"]
    assert best["A"]["magnitude"] == 20.0 and best["B"]["magnitude"] == 20.0
    assert smallest_detected(curves, rate=0.9)["o"]["A"]["magnitude"] == 10.0
    assert smallest_detected(curves, rate=1.01)["o"]["A"] is None
    assert latency_table(rows)["o"]["detected"] == 69 and latency_table(rows)["o"]["max"] == pytest.approx(0.08)
    # 3 runs with 0.6 s of false alarms over 122 runs x 1.8 s of contact-free motion (the failed run not counted)
    assert false_alarms_per_hour(rows)["o"] == pytest.approx(1.8 / (121 * 1.8) * 3600)
    text = report_text(rows, {"name": "t", "runs": 122})
    assert "122 of 122 runs done, 1 failed" in text and "| A | 20 N (20/20, 0.84–1.00) |" in text
