"""`nsmo` commands of sim/ run end to end (moved from tests/sim/test_scenario.py)."""

import dataclasses
import subprocess
import sys
import numpy as np
import pytest
from nsmo.sim import load_scenario
from _shared import GOOD, write


def _so100() -> str:
    from nsmo.model.catalog import example_robot_data_dir

    return str(example_robot_data_dir() / "example-robot-data" / "robots" / "so_arm_description" / "urdf" / "so100.urdf")


def test_cli_bad_scenario_exits_2(tmp_path):
    p = write(tmp_path, GOOD.replace("duration = 2.0", "duration = -1.0"))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "nsmo.cli", "run", "--scenario", str(p), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "key 'duration' = -1.0: expected a positive number" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()   # nothing written


def test_cli_duration_goes_through_the_same_checks(tmp_path, capsys):
    from nsmo.cli import main

    for bad in ("0.0004", "nan", "1e9"):
        assert main(["run", "paper-2dof", "--duration", bad, "--out", str(tmp_path / "x"), "--no-html"]) == 2
        assert "duration" in capsys.readouterr().err
    sc = load_scenario("paper-2dof")
    short, left_out = sc.with_duration(6.0)
    assert left_out == ["t6 ball hit", "t8 rope pull", "t10 ball hit"]
    assert [e.name for e in short.events] == ["t2 rope pull", "t4 ball hit"] and short.duration == 6.0
    assert len(sc.events) == 5 and sc.duration == 25.0            # the scenario itself is frozen: unchanged
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.duration = 1.0


@pytest.mark.parametrize("robot", ["paper_2dof", "double_pendulum", "so100"])
def test_new_scenario_is_sized_to_the_robot(tmp_path, robot, capsys):
    """`nsmo new-scenario`: thresholds from the robot's own contact-free estimate; the observer reads each event at
    1.8-3.5 times them (measured again here on the written file); both events detected, protected or not, and no
    flag outside them. SO-100 (largest gravity torque 0.46 N m) detected nothing with the generic scenario's 3 N m."""
    import tomllib

    from nsmo.cli import main
    from nsmo.report.metrics import run_metrics
    from nsmo.sim import run_scenario

    out = tmp_path / "s.toml"
    assert main(["new-scenario", _so100() if robot == "so100" else robot, "--out", str(out), "--quiet"]) == 0
    assert "times tau_s" in capsys.readouterr().out
    tau_s = np.asarray(tomllib.loads(out.read_text())["protection"]["tau_s"])
    for protected in (False, True):
        log = run_scenario(load_scenario(out), protected=protected)
        S = log.signals
        m = run_metrics(log, tau_s, 1e-3)
        assert [e["detected"] for e in m["events"]] == [True, True] and m["false_alarm_s"] == 0.0
        if not protected:
            for j, name in enumerate(log.event_names):
                on = np.flatnonzero(S["force"][:, j] > 0)
                est = np.abs(S["tau_d_hat"][on[0]:on[-1] + 100]) / tau_s
                assert 1.8 <= est.max() <= 3.5, name
    assert main(["new-scenario", "paper_2dof", "--out", str(out), "--quiet"]) == 2           # no silent overwrite
    assert "exists (give --force" in capsys.readouterr().err


def test_new_scenario_refuses_the_urdf_sidecar_path(tmp_path, capsys):
    """`nsmo new-scenario arm3.urdf --out arm3.toml` would write the scenario where the URDF's sidecar is read from
    (and the robot would then be loaded with a scenario as its settings): refused, naming both and a name to use."""
    from nsmo.cli import main

    urdf = tmp_path / "arm3.urdf"
    urdf.write_text(_paper_urdf())
    assert main(["new-scenario", str(urdf), "--out", str(tmp_path / "arm3.toml"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "arm3.toml: that is where" in err and "arm3-scenario.toml" in err
    assert not (tmp_path / "arm3.toml").exists()


def _paper_urdf() -> str:
    from nsmo.model.catalog import bundled_urdf_dir

    return (bundled_urdf_dir() / "paper_2dof.urdf").read_text()


def test_a_scenario_in_the_sidecars_place_is_named_as_one(tmp_path):
    """Issue 27 item 1: a scenario saved as arm3.toml beside arm3.urdf (by hand, or by an older nsmo) is read as the
    sidecar; the error says it is a scenario, and what to rename it to."""
    import nsmo

    (tmp_path / "arm3.urdf").write_text(_paper_urdf())
    (tmp_path / "arm3.toml").write_text('robot = "arm3.urdf"\nduration = 2.0\n[[events]]\nkind = "rope"\n')
    with pytest.raises(nsmo.ConfigError, match=r"arm3.toml.*scenario keys \['duration', 'events', 'robot'\]: it is an "
                                               r"nsmo scenario.*Rename it \(e.g. arm3-scenario.toml\)"):
        nsmo.load_robot(str(tmp_path / "arm3.urdf"))
