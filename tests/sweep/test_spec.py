"""Sweep files: parameters reproducible from the file and the index alone; bad input named before any run."""

import numpy as np
import pytest

from nsmo.errors import ConfigError, UnknownNameError
from nsmo.sweep import bundled_sweeps, load_sweep, sweep_listing
from nsmo.sweep.evaluate import build_scenario

HERE = __import__("pathlib").Path(__file__).resolve().parent
SWEEP = HERE / "push-2dof.toml"


def _write(tmp_path, text: str):
    path = tmp_path / "s.toml"
    path.write_text(SWEEP.read_text() + text)
    return path


def test_runs_and_parameters_are_reproducible_by_index():
    sw = load_sweep(SWEEP)
    assert sw.runs == 4 * 6 and len(sw.grid_points) == 4
    # run i takes grid point i mod 4; its random draws depend on (seed, i) only, not on which runs came before
    p7 = sw.parameters(7)
    assert p7["event.frame"] == "@link:1" and p7["event.force"] == 20.0
    assert load_sweep(SWEEP).parameters(7) == p7
    draws = [sw.parameters(i)["event.start"] for i in range(sw.runs)]
    assert len(set(draws)) == sw.runs and all(1.2 <= d <= 2.0 for d in draws)
    d = np.array(sw.parameters(3)["event.direction"])
    assert abs(np.linalg.norm(d) - 1) < 1e-12
    doc, factor = sw.document(p7)
    ev = doc["events"][0]
    assert factor == 1.0 and ev["kind"] == "push" and ev["end"] == pytest.approx(ev["start"] + 0.1)
    assert doc["plant"]["mass_scale"] == p7["plant.mass_scale"] and doc["duration"] == 2.5
    with pytest.raises(ConfigError, match="index"):
        sw.parameters(sw.runs)


def test_fingerprint_follows_what_sets_the_runs(tmp_path):
    a = load_sweep(SWEEP)
    assert load_sweep(_write(tmp_path, "")).fingerprint() == a.fingerprint()      # same runs, another file
    text = SWEEP.read_text().replace("seed = 11", "seed = 12")
    (tmp_path / "t.toml").write_text(text)
    assert load_sweep(tmp_path / "t.toml").fingerprint() != a.fingerprint()


@pytest.mark.parametrize("extra, key", [
    ('"event.at" = { uniform = [0.9, 0.1] }', "random.event.at.uniform"),                # lower > upper
    ('"event.at" = { gaussian = [0.5, 0.1] }', "random.event.at"),                       # no such distribution
    ('"event.force" = { uniform = [1.0, 2.0] }', "random.event.force"),                  # also in [grid]
    ('"masss" = { uniform = [1.0, 2.0] }', "random.masss"),                              # not a parameter
    ('"event.at" = { loguniform = [0.0, 1.0] }', "random.event.at.loguniform"),
])
def test_bad_random_entries_are_named(tmp_path, extra, key):
    with pytest.raises(ConfigError) as exc:
        load_sweep(_write(tmp_path, extra + "\n"))
    assert exc.value.key == key


def test_a_parameter_the_scenario_does_not_have_is_named_before_any_run(tmp_path):
    sw = load_sweep(_write(tmp_path, '"plant.mas_scale" = { uniform = [1.0, 1.1] }\n'))
    with pytest.raises(ConfigError, match="mas_scale"):
        build_scenario(sw, sw.parameters(0))


def test_bad_top_level_keys(tmp_path):
    for old, new, key in (("draws = 6", "draws = 0", "draws"), ('scenario = "paper-2dof"', 'scenario = "nope"', "scenario"),
                          ("seed = 11", "seed = 11\nobservers = [\"smo\", \"ekf\"]", "observers"),
                          ("seed = 11", "seed = 11\nwho = 1", "who")):
        (tmp_path / "b.toml").write_text(SWEEP.read_text().replace(old, new))
        with pytest.raises(ConfigError) as exc:
            load_sweep(tmp_path / "b.toml")
        assert exc.value.key == key
    with pytest.raises(UnknownNameError, match="ur5-detection"):
        load_sweep("no-such-sweep")


def test_bundled_sweeps_load_and_list():
    assert "ur5-detection" in bundled_sweeps()
    sw = load_sweep("ur5-detection")
    assert sw.runs == 5 * 6 * sw.draws and sw.model == "identified" and sw.observers == ("smo", "momentum", "kalman")
    assert "ur5-detection" in sweep_listing()


def test_metrics_keeps_what_is_asked_and_what_the_report_needs(tmp_path):
    from nsmo.sweep.evaluate import row_columns

    (tmp_path / "m.toml").write_text(SWEEP.read_text().replace("seed = 11", 'seed = 11\nmetrics = ["peak_ratio"]'))
    cols = row_columns(load_sweep(tmp_path / "m.toml"))
    assert "smo.peak_ratio" in cols and "kalman.latency_s" in cols and "quiet_s" in cols
    assert "smo.rms_Nm" not in cols and "peak_force_N" not in cols
    (tmp_path / "m.toml").write_text(SWEEP.read_text().replace("seed = 11", 'seed = 11\nmetrics = ["speed"]'))
    with pytest.raises(ConfigError, match="metrics"):
        load_sweep(tmp_path / "m.toml")
