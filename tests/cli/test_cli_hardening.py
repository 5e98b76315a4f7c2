"""Issue 26, the third audit: no command destroys an input or a file it did not write, bad files and values give a
named error (exit 2, no traceback), and the readers take what is unambiguous (a BOM, comments, quotes)."""

import json

import numpy as np
import pytest

from nsmo.cli import main


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("audit") / "run"
    assert main(["run", "paper-2dof", "--duration", "3", "--out", str(out), "--csv", "--no-html", "--no-figures",
                 "--quiet"]) == 0
    return out


def _refused(capsys, argv, *fragments):
    try:
        code = main(argv)
    except SystemExit as exc:                # argparse's own refusals (a bad option value)
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    for f in fragments:
        assert f in err, (f, err)
    return err


def test_no_command_writes_into_a_folder_that_holds_its_input(run_dir, tmp_path, capsys):
    import shutil

    copy = tmp_path / "run_copy"
    shutil.copytree(run_dir, copy)
    before = sorted(p.name for p in copy.iterdir())
    _refused(capsys, ["estimate", str(copy / "log.csv"), "--robot", "paper_2dof", "--out", str(copy)],
             "holds the input", "log.csv")
    _refused(capsys, ["identify", str(copy / "log.csv"), "--robot", "paper_2dof", "--out", str(copy)],
             "holds the input")
    _refused(capsys, ["run", "--scenario", str(copy / "scenario.toml"), "--out", str(copy)], "holds the input")
    assert sorted(p.name for p in copy.iterdir()) == before


def test_thresholds_and_trajectories_replace_only_their_own_files(run_dir, tmp_path, capsys):
    mine = tmp_path / "my_scenario.toml"
    mine.write_text('robot = "paper_2dof"\n')
    (tmp_path / "my_scenario.json").write_text('{"mine": true}\n')
    _refused(capsys, ["calibrate", str(run_dir / "log.csv"), "--robot", "paper_2dof", "--out", str(mine)],
             "was not written by this command (give --force")
    assert mine.read_text() == 'robot = "paper_2dof"\n' and "mine" in (tmp_path / "my_scenario.json").read_text()
    _refused(capsys, ["excite", "paper_2dof", "--duration", "2", "--iterations", "1", "--out",
                      str(run_dir / "log.csv")], "was not written by this command")
    traj = tmp_path / "t.csv"
    for _ in range(2):                                   # its own earlier output: replaced without --force
        assert main(["excite", "paper_2dof", "--duration", "2", "--harmonics", "2", "--iterations", "1",
                     "--out", str(traj)]) == 0


def test_the_folder_swap_puts_the_previous_output_back_when_interrupted(tmp_path, monkeypatch):
    import os

    from nsmo.report import folder

    out = tmp_path / "out"
    with folder.atomic_folder(out) as tmp:
        (tmp / "a.txt").write_text("first")
    real = os.replace
    calls = []

    def interrupted(src, dst):
        calls.append(dst)
        if len(calls) == 2:                              # between moving the old output away and the new one in
            raise KeyboardInterrupt
        return real(src, dst)

    monkeypatch.setattr(folder.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        with folder.atomic_folder(out) as tmp:
            (tmp / "a.txt").write_text("second")
    monkeypatch.setattr(folder.os, "replace", real)
    assert (out / "a.txt").read_text() == "first"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".nsmo")]


@pytest.mark.parametrize("argv, fragment", [
    (["--columns", "missing.toml"], "missing.toml: key '<file>'"),
    (["--thresholds", "."], "a TOML file (this is a folder)"),
    (["--rate", "1e7"], "argument --rate"),
    (["--rate", "20000"], "more than 10 times the log's own"),
    (["--max-gap", "nan"], "max gap nan: expected a number of periods >= 1"),
    (["--max-gap", "0"], "max gap 0.0: expected a number of periods >= 1"),
])
def test_estimate_options_are_bounded_and_files_named(run_dir, tmp_path, capsys, argv, fragment):
    _refused(capsys, ["estimate", str(run_dir / "log.csv"), "--robot", "paper_2dof", "--out", str(tmp_path / "e"),
                      *argv], fragment)
    assert not (tmp_path / "e").exists()


@pytest.mark.parametrize("argv, fragment", [
    (["--rate", "0"], "argument --rate"), (["--rate", "-10"], "argument --rate"), (["--rate", "1e9"], "argument --rate"),
    (["--duration", "1e5"], "duration: expected a period in (0, 3600] s"),
    (["--max-excursion", "nan"], "max_excursion: expected a positive distance"),
    (["--margin", "-0.2"], "margin: expected a fraction in [0, 0.5)"), (["--pose", "0,0,0"], "--pose 0,0,0"),
])
def test_excite_options_are_bounded(tmp_path, capsys, argv, fragment):
    _refused(capsys, ["excite", "paper_2dof", "--out", str(tmp_path / "x.csv"), *argv], fragment)
    assert not (tmp_path / "x.csv").exists()


def test_identify_a_payload_on_the_fixed_base_is_named(run_dir, tmp_path, capsys):
    for frame in ("universe", "base_link"):
        _refused(capsys, ["identify", str(run_dir / "log.csv"), "--robot", "paper_2dof", "--payload", frame, "--out",
                          str(tmp_path / "p")], f"frame '{frame}' is on the fixed base")


def test_csv_variants_are_read_or_named(run_dir, tmp_path, capsys):
    from nsmo.errors import LogError
    from nsmo.io import read_csv

    lines = (run_dir / "log.csv").read_text().splitlines()
    ref = read_csv(run_dir / "log.csv")
    variants = {"bom.csv": ("\ufeff" + "\n".join(lines)), "quoted.csv": "\n".join(
        ",".join(f'"{c}"' for c in line.split(",")) for line in lines), "trailing.csv": "\n".join(
        line + "," for line in lines), "comment.csv": "# arm 3, Tuesday\n" + "\n".join(lines)}
    for name, text in variants.items():
        (tmp_path / name).write_text(text + "\n", encoding="utf-8")
        got = read_csv(tmp_path / name)
        np.testing.assert_array_equal(got.q, ref.q)
        np.testing.assert_array_equal(got.tau, ref.tau)
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "header.csv").write_text(lines[0] + "\n")
    with pytest.raises(LogError, match="empty.csv: empty file"):
        read_csv(tmp_path / "empty.csv")
    with pytest.raises(LogError, match="header.csv: no rows of data after the header"):
        read_csv(tmp_path / "header.csv")
    assert main(["estimate", str(run_dir / "log.csv"), "--robot", "paper_2dof", "--torque-sign", "-1,1", "--out",
                 str(tmp_path / "ts"), "--no-html"]) == 0              # the documented spelling (not only '=')
    assert "-1" in json.dumps(json.loads((tmp_path / "ts" / "nsmo-output.json").read_text())["command"])


def test_an_npz_whose_time_is_text_is_named(tmp_path):
    from nsmo.errors import LogError
    from nsmo.io import read_npz

    np.savez(tmp_path / "bad.npz", t=np.array(["a", "b"]), q=np.zeros((2, 2)), tau=np.zeros((2, 2)),
             joint_names=np.array(["joint1", "joint2"]))
    with pytest.raises(LogError, match=r"bad.npz: 't' is not numbers \(it holds <U1\)"):
        read_npz(tmp_path / "bad.npz")


def test_unit_mistakes_are_named(run_dir, tmp_path, capsys):
    """Issue 26 item 3: a log in degrees, stamps in ms without --time-unit, thresholds at the effort limit, and
    (item 7) gains designed for 1 kHz run on a 50 Hz log: each is refused, saying what was probably meant."""
    from nsmo.io import JointLog, read_csv, write_csv

    log = read_csv(run_dir / "log.csv")
    write_csv(JointLog(log.t, np.rad2deg(log.q), log.joint_names, tau=log.tau), tmp_path / "deg.csv")
    write_csv(JointLog(log.t * 1e3, log.q, log.joint_names, tau=log.tau), tmp_path / "ms.csv")
    _refused(capsys, ["estimate", str(tmp_path / "deg.csv"), "--robot", "paper_2dof", "--out", str(tmp_path / "a")],
             "joint joint1: positions", "fit the limits in degrees")
    _refused(capsys, ["estimate", str(tmp_path / "ms.csv"), "--robot", "paper_2dof", "--out", str(tmp_path / "b")],
             "at 1 Hz", "--time-unit ms would make it 1000 Hz")
    assert main(["estimate", str(tmp_path / "ms.csv"), "--robot", "paper_2dof", "--time-unit", "ms", "--no-html",
                 "--out", str(tmp_path / "c")]) == 0
    thr = tmp_path / "thr.toml"
    thr.write_text("[protection]\ntau_s = [42.0, 1.0]\n")                    # the paper arm's limits are 10 N m
    assert main(["run", "paper-2dof", "--duration", "0.5", "--thresholds", str(thr), "--out", str(tmp_path / "r"),
                 "--no-html", "--no-figures", "--quiet"]) == 0          # on purpose, it turns detection off: a warning
    assert "warning: " in capsys.readouterr().err
    from nsmo import ConfigError, load_robot
    from nsmo.detect.provenance import check_within_effort

    with pytest.raises(ConfigError, match="joint joint1's 42 N m is at or above its limit 10 N m"):
        check_within_effort([42.0, 1.0], load_robot("paper_2dof"), "nsmo calibrate")     # calibrate refuses it
    _refused(capsys, ["estimate", str(run_dir / "log.csv"), "--robot", "paper_2dof", "--rate", "50", "--gains",
                      str(run_dir / "gains.json"), "--out", str(tmp_path / "g")], "need a period of at most",
             "not the log's 0.02 s (50 Hz)")
