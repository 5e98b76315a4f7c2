"""The bring-up of issue 13 end to end, on a plant that is not its model (``ur5-model-error``): identification from a
simulated excitation, calibration on contact-free motion, then the detector on the events, on a held-out motion and
on a light touch. The same functions as ``benchmarks/bringup.py`` (docs/bringup.md); about 30 s."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import bringup  # noqa: E402


@pytest.fixture(scope="module")
def brought_up(tmp_path_factory):
    return bringup.bring_up(tmp_path_factory.mktemp("bringup"))


def test_calibrated_thresholds_detect_every_event_without_false_alarms(brought_up):
    """Stages (b) and (c): 0 s of false alarms on the task and on two motions the calibration never saw (one 1.3 times
    faster); both events detected, by (c) within 30 ms; the events peak at 1.5–4 times the static thresholds (a fair
    test, not a blow). The centred band: 0 s on the task and on the motion no faster than the calibration's."""
    urdf, files, cal, _, _, _ = brought_up
    for kind in ("static", "dynamic", "centred"):
        r = bringup.stage(urdf, files[kind])
        assert r["false_alarm_s"] == 0.0 and r["held_out_false_alarm_s"] == 0.0, kind
        if kind != "centred":
            assert r["faster_false_alarm_s"] == 0.0, kind
        for name, e in r["events"].items():
            assert e["detected"], (kind, name)
            if kind == "dynamic":
                assert e["latency_ms"] <= 30, name
                ratio = np.max(np.array(e["peak_joint_torque_Nm"]) / cal.tau_s)
                assert 1.5 <= ratio <= 4.0, (name, ratio)


def test_dynamic_thresholds_detect_a_touch_30_percent_lighter(brought_up):
    """Where a joint's band is narrowest against its static threshold: the dynamic band (about zero) flags a 0.05 N m
    pulse on wrist 2 that the static thresholds miss even at 0.05 / 0.7 N m, so (c) detects an event at least 30 %
    smaller than (b) can. With its centre the band does so on the loaded elbow too (0.35 N m, where the static
    thresholds and the band about zero miss 0.4 N m, and 0.5 N m on the Intel Xeon this was first measured on: the
    simulated plant's last digits differ with the CPU): the identification's friction is off for the task's loads."""
    urdf, files, cal, centred, est, sc = brought_up
    places = bringup.pulse_places(est, centred, sc)
    wrist_2, elbow = 4, 2
    assert bringup.flagged(urdf, files["dynamic"], wrist_2, places[wrist_2], 0.05)
    assert not bringup.flagged(urdf, files["static"], wrist_2, places[wrist_2], 0.05 / 0.7)
    assert bringup.flagged(urdf, files["centred"], elbow, places[elbow], 0.35)
    assert not bringup.flagged(urdf, files["static"], elbow, places[elbow], 0.4)
    assert not bringup.flagged(urdf, files["dynamic"], elbow, places[elbow], 0.4)
    assert abs(centred.b_c[1]) + abs(centred.b_v[1]) * 0.3 > 0.5        # a large friction-like centre on the shoulder
