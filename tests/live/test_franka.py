"""nsmo drive on a franka-sim FR3 through libfranka's wire protocol (pylibfranka): the loop holds the arm while
scripted pushes act, flags them within 30 ms on the robot's clock, and refuses bad input before the arm moves."""

import json

import numpy as np
import pytest

from _shared import run_nsmo

#: The arm's pose when franka-sim starts (its ARM_INITIAL_Q).
HOME = [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785]


def _flag_latency_ms(drive_dir, onset_message_id: int) -> float:
    """Robot-clock ms from a push's onset to the first flag after it (the robot clock is the message id, in ms)."""
    d = np.load(drive_dir / "drive.npz")
    t_abs = (d["t"] + float(d["t_start"])) * 1e3
    after = np.flatnonzero((t_abs >= onset_message_id - 0.5) & d["flags"].any(axis=1))
    return float(t_abs[after[0]] - onset_message_id) if after.size else np.inf


def test_hold_flags_every_push_within_30_ms_and_nothing_else(franka_server, fr3_urdf, tmp_path):
    """Two pushes on the forearm (link5) of 20 N and 30 N, 0.4 s each, while the arm holds its pose; the MJCF has
    joint friction and armature the URDF lacks. Static thresholds of 3 N m (joints 1-4) and 1 N m (5-7)."""
    scene = {"joints": {"frictionloss": [0.4] * 4 + [0.2] * 3, "armature": [0.05] * 4 + [0.02] * 3},
             "pushes": [{"body": "link5", "start": 1.5, "duration": 0.4, "force": [0, 20, 0]},
                        {"body": "link5", "start": 3.0, "duration": 0.4, "force": [0, -30, 0]}]}
    server = franka_server(scene)
    thr = tmp_path / "thr.toml"
    thr.write_text("[protection]\ntau_s = [3.0, 3.0, 3.0, 3.0, 1.0, 1.0, 1.0]\n")
    out = tmp_path / "hold"
    proc = run_nsmo("drive", server.address, "--robot", fr3_urdf, "--out", out, "--hold", "--duration", 4.5,
                    "--thresholds", thr, "--strategy", 0, "--quiet", "--no-html")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    m = json.loads((out / "metrics.json").read_text())
    pushes = [e for e in server.events() if e["kind"] == "push" and e["event"] == "onset"]
    assert len(pushes) == 2
    for push in pushes:
        peak = max(abs(x) for x in push["tau"])
        assert 2.0 <= peak / 3.0 <= 4.0                      # each push is 2-4 times the thresholds
        assert _flag_latency_ms(out, push["message_id"]) <= 30.0
    flagged = m["flagged_intervals"]
    starts = sorted({round(r["start"], 1) for r in flagged})
    assert all(any(abs(s - p["t"]) < 0.1 for p in pushes) for s in starts), flagged   # no flag but at the pushes
    assert max(m["tracking_rms"]) < 0.01
    assert m["command_success_rate"]["last"] >= 0.9
    assert m["periods"]["median_s"] == pytest.approx(1e-3)
