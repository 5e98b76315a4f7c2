"""Command line: listing, and errors as a message with exit status 2 (no traceback)."""

import subprocess
import sys
from pathlib import Path


import nsmo.sim.scenario
from nsmo.cli import main
from nsmo.model.catalog import CATALOG


def test_robots_lists_catalog(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in CATALOG:
        assert name in out


def test_info_prints_mass_matrix(capsys):
    assert main(["info", "paper_2dof"]) == 0
    out = capsys.readouterr().out
    assert "0.4706" in out and "0.2226" in out  # M11(q=0) = 0.442 + 0.0286, M22


def test_error_exit_status_two_without_traceback():
    proc = subprocess.run([sys.executable, "-m", "nsmo.cli", "info", "no_such_robot"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert "nsmo: error: unknown robot 'no_such_robot'" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_design_json_paper_preset(capsys):
    import json

    assert main(["design", "paper_2dof", "--preset", "paper", "--json", "--lipschitz-samples", "50"]) == 0
    rep = json.loads(capsys.readouterr().out)
    ev = sorted(re for re, im in rep["observer"]["eigenvalues"])
    assert abs(ev[0] + 72.23) < 0.01 and abs(ev[-1] + 36.2) < 0.01
    from nsmo.design import ObserverGains, certify_gamma, descriptor_form

    g = ObserverGains.paper()                       # the bisection of Theorem 1's LMI, sharp to 1 % in tests/design
    assert abs(rep["theorem1"]["gamma_certified"] - certify_gamma(descriptor_form(2, g.Phi), g.L)) < 0.01
    assert rep["appendix1_lmi"]["eta"] < 1e-8
    assert rep["controller"]["rho"] == [40.01, 40.01]


def test_design_text_recommended(capsys):
    assert main(["design", "ur5", "--lipschitz-samples", "50"]) == 0
    out = capsys.readouterr().out
    assert "(Hurwitz)" in out and "NOT Hurwitz" not in out and "Theorem 1 certified for gamma <" in out


def test_design_refuses_bad_options_and_skips_the_lmi_when_asked(capsys):
    assert main(["design", "paper_2dof", "--counts", "0"]) == 2
    assert "--counts 0: expected at least 4" in capsys.readouterr().err
    assert main(["design", "paper_2dof", "--lipschitz-samples", "0"]) == 2
    assert "--lipschitz-samples 0" in capsys.readouterr().err
    assert main(["design", "ur5", "--no-lmi", "--lipschitz-samples", "20"]) == 0
    out = capsys.readouterr().out
    assert "Appendix I LMI" not in out and "(Hurwitz)" in out and "NOT Hurwitz" not in out


def test_progress_lines_when_not_a_terminal_and_quiet(tmp_path, capsys):
    import pytest

    assert main(["run", "paper-2dof", "--duration", "2", "--out", str(tmp_path / "a"), "--no-html"]) == 0   # a rope
    err = capsys.readouterr().err
    for line in ("protected run: 20 %", "protected run: 100 %", "unprotected run: 100 %", "writing metrics"):
        assert line in err
    assert main(["run", "paper-2dof", "--duration", "0.5", "--out", str(tmp_path / "b"), "--no-html", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert "%" not in captured.err and "running" not in captured.out
    with pytest.raises(SystemExit):
        main(["--version"])
    import tomllib

    version = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())["project"]["version"]
    assert capsys.readouterr().out.strip() == f"nsmo {version}" == "nsmo 0.3.0"


def test_scenarios_and_robots_check(capsys):
    from nsmo.sim.scenario import bundled_scenarios

    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split()[1] for line in out.splitlines() if line.strip()}
    assert set(bundled_scenarios()) <= set(rows) and rows["paper-2dof"] == "paper_2dof" and rows["ur5-model-error"] == "ur5"
    assert main(["robots", "--check"]) == 0
    out = capsys.readouterr().out
    joints = {line.split()[0]: line.split()[1] for line in out.splitlines()[1:] if line.strip()}
    assert joints["paper_2dof"] == "2" and joints["ur5"] == "6" and joints["panda"] == "7"


def test_a_closed_pipe_ends_quietly():
    """`nsmo robots --check | head -1`: the reader goes away; nsmo stops without a traceback."""
    proc = subprocess.Popen([sys.executable, "-m", "nsmo.cli", "robots", "--check"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, bufsize=1)
    assert proc.stdout.readline().startswith("name")
    proc.stdout.close()
    _, err = proc.communicate(timeout=120)
    assert "Traceback" not in err and proc.returncode in (0, 141, -13)


def test_run_on_another_robot_with_the_replay_elsewhere(tmp_path, capsys):
    import json

    html = tmp_path / "replays" / "ur3.html"
    html.parent.mkdir()
    out = tmp_path / "run"
    assert main(["run", "generic-rope-ball", "--robot", "ur3", "--duration", "0.2", "--out", str(out), "--html", str(html),
                 "--quiet"]) == 0
    capsys.readouterr()
    m = json.loads((out / "metrics.json").read_text())
    assert m["robot"] == "ur3" and "ur3_robot.urdf" in m["provenance"]["robot_source"] and len(m["tau_s"]) == 6
    assert html.stat().st_size > 10_000 and not (out / "replay.html").exists()
    assert main(["run", "paper-2dof", "--duration", "0.2", "--out", str(tmp_path / "x"), "--speed", "0"]) == 2
    assert "--speed 0.0: expected a positive playback speed" in capsys.readouterr().err


def test_run_meshcat_prints_the_viewer_first():
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        proc = subprocess.run([sys.executable, "-m", "nsmo.cli", "run", "paper-2dof", "--duration", "0.2", "--meshcat",
                               "--speed", "20", "--no-html", "--quiet", "--out", f"{d}/o"], capture_output=True, text=True,
                              timeout=180)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    viewer = next(i for i, line in enumerate(lines) if line.startswith("meshcat viewer: http://"))
    table = next(i for i, line in enumerate(lines) if line.startswith("protected"))
    assert viewer < table


def test_bench_speed_only(tmp_path, capsys):
    import json

    assert main(["bench", "--quick", "--no-quality", "--json", str(tmp_path / "b.json")]) == 0
    rep = json.loads((tmp_path / "b.json").read_text())
    assert rep["quality"] == [] and set(rep["speed"]) == {"paper_2dof", "ur5", "panda"}


def test_an_undetected_event_is_explained_and_a_scenario_can_be_shown(tmp_path, capsys):
    """With τ_s = 100 N m the t2 rope (15 N at the tip) cannot raise a flag: the summary says so, with the ratio."""
    import re

    (tmp_path / "t.toml").write_text("[protection]\ntau_s = 100.0\n")
    assert main(["run", "paper-2dof", "--duration", "3", "--thresholds", str(tmp_path / "t.toml"), "--out",
                 str(tmp_path / "o"), "--no-html", "--quiet"]) == 0
    out = capsys.readouterr().out
    m = re.search(r"not detected: t2 rope pull: its largest joint torque was ([\d.]+) times tau_s", out)
    assert m and 0.02 < float(m.group(1)) < 0.05                      # ~3.2 N m on joint 1 against 100 N m
    assert main(["scenarios", "--show", "paper-2dof"]) == 0
    assert capsys.readouterr().out == (Path(nsmo.sim.scenario.bundled_dir()) / "paper-2dof.toml").read_text()
    assert main(["scenarios", "--show", "nope"]) == 2
    assert "unknown scenario 'nope'" in capsys.readouterr().err


def test_info_prints_small_inertias_in_significant_digits(capsys):
    """SO-100's wrist inertia is 2.2e-05 kg m^2: printed as such, not as 0.00002 (or 0)."""
    from nsmo.model.catalog import example_robot_data_dir

    so100 = example_robot_data_dir() / "example-robot-data" / "robots" / "so_arm_description" / "urdf" / "so100.urdf"
    assert main(["info", str(so100)]) == 0
    out = capsys.readouterr().out
    m = out[out.index("M(q0) ="):out.index("G(q0)")]
    assert "e-05" in m and "0.00002 " not in m


def test_run_clip_to_limits(tmp_path, capsys):
    (tmp_path / "s.toml").write_text((Path(nsmo.sim.scenario.bundled_dir()) / "paper-2dof.toml").read_text()
                                     .replace("amplitude = [1.5, 5.0]", "amplitude = [4.0, 5.0]"))
    args = ["run", "--scenario", str(tmp_path / "s.toml"), "--duration", "0.5", "--no-html", "--quiet"]
    assert main(args + ["--out", str(tmp_path / "a")]) == 2
    assert "limits" in capsys.readouterr().err
    assert main(args + ["--out", str(tmp_path / "b"), "--clip-to-limits"]) == 0
    assert "nsmo: warning:" in capsys.readouterr().err


def test_run_without_figures_writes_metrics_and_logs_only(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "paper-2dof", "--duration", "0.5", "--out", str(out), "--no-html", "--no-figures",
                 "--quiet"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["gains.json", "log.npz", "metrics.json", "nsmo-output.json",
                                                     "scenario.toml"]
    assert "fig3" not in capsys.readouterr().out


def test_version_and_import_nsmo_load_neither_pinocchio_nor_numba(tmp_path):
    """Issue 27 item 8: `nsmo --version` took 4 s; `import nsmo` now defers every stage (and the names it exports)
    to first use, so the version and the error types come without Pinocchio, numba or NumPy."""
    import subprocess
    import sys

    code = ("import sys\nfrom nsmo.cli import main\ntry:\n    main(['--version'])\nexcept SystemExit:\n    pass\n"
            "import nsmo\nassert issubclass(nsmo.ConfigError, nsmo.NsmoError)\n"
            "print(sorted(m for m in ('pinocchio', 'numba', 'numpy') if m in sys.modules))\n"
            "print(nsmo.ControlCycle.__module__, 'pinocchio' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True).stdout
    assert out.splitlines()[1:] == ["[]", "nsmo.control.cycle True"]


def test_design_says_what_to_do_when_theorem_1_does_not_cover_the_estimate():
    """Issue 27 item 8: "does NOT cover the estimate" gave no next step."""
    from nsmo.report.design import _theorem1

    text = "\n".join(_theorem1({"gamma_certified": 0.5, "holds_for_estimate": False}))
    assert "does NOT cover" in text and "Nothing to do unless" in text and "nsmo estimate" in text
    assert "does NOT" not in "\n".join(_theorem1({"gamma_certified": 5.0, "holds_for_estimate": True}))
