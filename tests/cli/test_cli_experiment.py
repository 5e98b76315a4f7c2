"""`nsmo` commands of report/ run end to end (moved from tests/report/test_experiment.py)."""

import json
import numpy as np
from nsmo.cli import main
from nsmo.report.plots import FIGURES
from nsmo.sim import load_scenario
from _shared import check_schema


def test_short_run_writes_files(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "paper-2dof", "--duration", "6", "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"metrics.json", "log.npz", *FIGURES} <= names
    assert not any(n.startswith(".nsmo-") for n in (p.name for p in tmp_path.iterdir()))
    m = json.loads((out / "metrics.json").read_text())
    check_schema(m)
    log = np.load(out / "log.npz")
    for tag in ("protected", "unprotected"):
        for sig in ("t", "q", "q_hat", "v", "v_hat", "tau_d", "tau_d_hat", "flags", "u", "u_bound", "q_ref", "q_cmd"):
            assert log[f"{tag}/{sig}"].shape[0] == 6000
    assert list(log["event_names"][:2]) == ["t2 rope pull", "t4 ball hit"]


def test_output_folders_are_refused_replaced_whole_or_checked_before_running(tmp_path, capsys):
    import json

    from nsmo.cli import main

    other = tmp_path / "mine"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert main(["run", "paper-2dof", "--duration", "0.5", "--out", str(other), "--no-html"]) == 2
    assert "a folder with other files (notes.txt) that is not an earlier nsmo output" in capsys.readouterr().err
    out = tmp_path / "run"
    assert main(["run", "paper-2dof", "--duration", "0.5", "--out", str(out)]) == 0
    assert (out / "replay.html").exists()
    marker = json.loads((out / "nsmo-output.json").read_text())
    assert marker["versions"]["nsmo"] and marker["versions"]["pin"] and "run" in marker["command"]
    assert main(["run", "paper-2dof", "--duration", "0.5", "--out", str(out), "--no-html"]) == 0
    assert not (out / "replay.html").exists()                 # replaced whole: no stale replay survives
    (tmp_path / "afile").write_text("")
    assert main(["run", "paper-2dof", "--out", str(tmp_path / "afile" / "sub"), "--no-html"]) == 2
    assert "cannot write there" in capsys.readouterr().err
    assert main(["run", "paper-2dof", "--out", str(tmp_path / "r2"), "--html", "/proc/x/r.html"]) == 2
    assert "--html /proc/x/r.html: cannot write there" in capsys.readouterr().err
    assert not (tmp_path / "r2").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".nsmo")]


def test_a_run_folder_reproduces_itself(tmp_path):
    """scenario.toml holds every default explicitly (the observer's chosen bandwidth and layer, every protection key,
    each event's frame and parameters); `nsmo run --scenario scenario.toml` gives the same metrics and log."""
    import tomllib

    from nsmo.cli import main

    assert main(["run", "paper-2dof", "--duration", "3", "--out", str(tmp_path / "a"), "--no-html", "--quiet"]) == 0
    doc = tomllib.loads((tmp_path / "a" / "scenario.toml").read_text())
    og = load_scenario("paper-2dof").observer
    assert doc["duration"] == 3.0 and doc["observer"]["bandwidth"] == og.bandwidth and doc["protection"]["hold"] == 0.05
    assert doc["observer"]["boundary_layer"] == og.boundary_layer
    assert {"debounce", "c_v", "phi_p", "bounds"} <= set(doc["protection"]) and len(doc["events"]) == 1
    assert doc["events"][0]["frame"] == "end_effector" and doc["events"][0]["length"] > 0
    assert main(["run", "--scenario", str(tmp_path / "a" / "scenario.toml"), "--out", str(tmp_path / "b"), "--no-html",
                 "--quiet"]) == 0
    a, b = (json.loads((tmp_path / d / "metrics.json").read_text()) for d in "ab")
    for m in (a, b):
        m.pop("provenance")
        for r in m["runs"].values():
            r.pop("realtime_factor")
    assert a == b
    x, y = (np.load(tmp_path / d / "log.npz") for d in "ab")
    for k in x.files:
        np.testing.assert_array_equal(x[k], y[k], err_msg=k)


def test_the_compile_notice_prints_on_the_first_run_only(tmp_path, monkeypatch, capsys):
    """Issue 27 item 8: "the first run also compiles nsmo's kernels" printed on every run; now only until a run of
    this installation has filled the cache."""
    from nsmo.cli import main

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))       # where the marker is looked for
    for k, expected in ((0, True), (1, False)):
        assert main(["run", "paper-2dof", "--duration", "0.5", "--out", str(tmp_path / f"r{k}"), "--no-html",
                     "--no-figures"]) == 0
        assert ("also compiles nsmo's kernels" in capsys.readouterr().out) is expected


def test_run_strategy_sets_the_reaction_over_the_scenarios(tmp_path, capsys):
    out = tmp_path / "stop2"
    assert main(["run", "paper-2dof", "--duration", "3", "--strategy", "stop2", "--no-html", "--no-figures",
                 "--quiet", "--out", str(out)]) == 0
    log = np.load(out / "log.npz")
    mode = log["protected/mode"]
    assert (mode == 3).any() and mode[-1] == 3          # the rope at 1.5 s stops the arm; it stays stopped
    assert '"stop2"' in (out / "scenario.toml").read_text()
    try:                                                 # argparse refuses it: exit status 2, the value named
        main(["run", "paper-2dof", "--strategy", "stop9", "--out", str(tmp_path / "x")])
    except SystemExit as exc:
        assert exc.code == 2
    else:
        raise AssertionError("--strategy stop9 was accepted")
    assert "stop9" in capsys.readouterr().err and not (tmp_path / "x").exists()
