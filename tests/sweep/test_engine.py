"""Running sweeps: a process pool and a real Dask cluster give identical rows; a sweep resumes; failures are rows;
bad input is refused before any run."""

import json
import subprocess
import sys

import numpy as np
import pytest

from nsmo.cli import main
from nsmo.errors import ConfigError, NsmoError
from nsmo.report.sweep import read_rows
from nsmo.sweep import evaluate_run, load_sweep, run_sweep

HERE = __import__("pathlib").Path(__file__).resolve().parent
SWEEP = HERE / "push-2dof.toml"


def _same(a: dict, b: dict) -> None:
    assert set(a) == set(b)
    for k in a:
        if k == "wall_s":
            continue
        if a[k].dtype == object:
            assert a[k].tolist() == b[k].tolist(), k
        else:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


@pytest.fixture(scope="module")
def pool_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "pool"
    run = run_sweep(load_sweep(SWEEP), out, workers=2, quiet=True)
    assert (run.ran, run.done, run.failed, run.engine) == (24, 24, 0, "process pool")
    return out


def test_rows_and_folder(pool_folder):
    rows = read_rows(pool_folder)
    assert rows["index"].tolist() == list(range(24))
    meta = json.loads((pool_folder / "sweep.json").read_text())
    assert meta["runs"] == 24 and set(meta["thresholds"]) == {"joints", "smo", "momentum", "kalman"}
    assert (pool_folder / "sweep.toml").read_text() == SWEEP.read_text()
    force, torque = rows["p.event.force"], rows["peak_joint_torque_Nm"]
    # the pushes are real: 20 N pushes carry many times the joint torque of 1 N ones (each run its own direction),
    # and every push at 3 times an observer's thresholds is detected within 60 ms
    big, small = force == 20.0, force == 1.0
    assert np.median(torque[big]) > 8 * np.median(torque[small])
    for obs in ("smo", "momentum", "kalman"):
        strong = torque >= 3 * max(meta["thresholds"][obs])
        assert strong.sum() >= 5, obs
        assert (rows[f"{obs}.detected"][strong] == 1).all(), obs
        lat = rows[f"{obs}.latency_s"][strong]
        assert np.all((lat > 0) & (lat < 0.06)), obs
        assert not rows[f"{obs}.detected"][small].any(), obs       # 1 N: a tenth of the thresholds' torque
        assert np.all(rows[f"{obs}.rms_Nm"] < 0.3) and np.all(rows[f"{obs}.false_alarm_s"] == 0), obs
    assert (rows["error"] == "").all()


def test_a_dask_cluster_gives_the_pools_rows(pool_folder, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
        run = run_sweep(load_sweep(SWEEP), tmp_path / "dask", cluster=cl.scheduler_address, quiet=True)
    assert (run.engine, run.done, run.workers) == ("dask", 24, 2)
    _same(read_rows(pool_folder), read_rows(tmp_path / "dask"))


def test_a_sweep_resumes_where_it_stopped(pool_folder, tmp_path):
    sw = load_sweep(SWEEP)
    first = run_sweep(sw, tmp_path / "r", workers=1, limit=5, quiet=True)
    assert (first.ran, first.done) == (5, 5)
    again = run_sweep(sw, tmp_path / "r", workers=2, quiet=True)          # another worker count: same rows
    assert (again.ran, again.done) == (19, 24)
    assert len(list((tmp_path / "r" / "rows").glob("part-*.parquet"))) == 1       # merged once every run is done
    _same(read_rows(pool_folder), read_rows(tmp_path / "r"))
    assert run_sweep(sw, tmp_path / "r", workers=1, quiet=True).ran == 0


def test_one_run_is_its_row_on_any_process(pool_folder):
    rows = read_rows(pool_folder)
    thresholds = json.loads((pool_folder / "sweep.json").read_text())["thresholds"]
    row = evaluate_run(load_sweep(SWEEP), thresholds, 13)
    for k, v in row.items():
        if k != "wall_s":
            assert rows[k][13] == v or (v != v and rows[k][13] != rows[k][13]), k


def test_a_failed_run_is_a_row_and_the_sweep_goes_on(tmp_path):
    # A push force drawn around 0: the negative ones are refused by the scenario, at run time; the first draw of each
    # grid point (checked before the runs) is positive with this seed.
    text = SWEEP.read_text().replace('"event.force" = [1.0, 20.0]', '"event.at" = [0.5, 0.9]').replace(
        '"plant.mass_scale"', '"event.force" = { normal = [3.0, 3.0] }\n"plant.mass_scale"')
    path = tmp_path / "f.toml"
    path.write_text(text)
    sw = load_sweep(path)
    assert all(sw.parameters(i)["event.force"] >= 0 for i in range(4))
    negative = [i for i in range(sw.runs) if sw.parameters(i)["event.force"] < 0]
    assert negative
    run = run_sweep(sw, tmp_path / "f", workers=1, quiet=True)
    rows = read_rows(tmp_path / "f")
    assert run.done == sw.runs and run.failed == len(negative)
    failed = np.flatnonzero(rows["error"] != "").tolist()
    assert failed == negative and "event.force" in rows["error"][failed[0]]
    assert np.isnan(rows["smo.latency_s"][failed]).all()


def test_bad_input_is_refused_before_any_run(pool_folder, tmp_path):
    other = tmp_path / "o.toml"
    other.write_text(SWEEP.read_text().replace("seed = 11", "seed = 99"))
    with pytest.raises(ConfigError, match="holds sweep 'push-2dof'"):
        run_sweep(load_sweep(other), pool_folder, workers=1, quiet=True)
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="other files"):
        run_sweep(load_sweep(SWEEP), tmp_path / "full", workers=1, quiet=True)
    bad = tmp_path / "p.toml"
    bad.write_text(SWEEP.read_text() + '"plant.mas_scale" = { uniform = [1.0, 1.1] }\n')
    with pytest.raises(ConfigError, match="mas_scale"):
        run_sweep(load_sweep(bad), tmp_path / "p", workers=1, quiet=True)
    assert not (tmp_path / "p").exists()
    with pytest.raises(NsmoError, match="no Dask scheduler"):
        run_sweep(load_sweep(SWEEP), tmp_path / "c", cluster="tcp://127.0.0.1:9", quiet=True)
    assert not (tmp_path / "c").exists()


def test_command_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "--list"]) == 0
    assert "ur5-detection" in capsys.readouterr().out
    assert main(["sweep", str(SWEEP), "--out", "s", "--limit", "4", "--workers", "1", "--quiet"]) == 0
    assert "4 of 24 runs done, 0 failed" in capsys.readouterr().out and (tmp_path / "s" / "report.md").is_file()
    assert json.loads((tmp_path / "s" / "summary.json").read_text())["done"] == 4
    assert main(["sweep", str(SWEEP), "--out", "s", "--limit", "0"]) == 2
    assert "--limit" in capsys.readouterr().err
    assert main(["sweep", "nope", "--out", "t"]) == 2
    assert "unknown sweep 'nope'" in capsys.readouterr().err
    proc = subprocess.run([sys.executable, "-m", "nsmo.cli", "sweep", "ur5-detection"], capture_output=True, text=True)
    assert proc.returncode == 2 and "--out" in proc.stderr and "Traceback" not in proc.stderr
