"""Committed tables equal the runs they come from."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


def _benchmark(name: str):
    """The module of ``benchmarks/NAME.py`` (imported as the scripts import each other, with benchmarks/ on the path)."""
    import importlib

    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.pop(0)


def test_bringup_table_is_the_committed_run():
    bringup = _benchmark("bringup")
    text = (ROOT / "docs" / "bringup.md").read_text()
    for name, tab in bringup.doc_tables().items():                   # `python benchmarks/bringup.py --write-docs`
        assert f"<!-- bringup:{name} -->\n{tab}\n<!-- /bringup:{name} -->" in text, name


def test_the_fr3_reactions_table_is_the_committed_run():
    """docs/reactions.md's franka-sim FR3 table is `python benchmarks/live_reactions.py PYTHON --write-docs`'s, from
    the committed JSON (the run itself is wall-clock paced and takes minutes; tests/live/test_franka.py re-runs three
    of its reactions)."""
    live_reactions = _benchmark("live_reactions")
    rows = json.loads((ROOT / "benchmarks" / "results" / "live_reactions.json").read_text())["rows"]
    assert {r["reaction"] for r in rows} == set(live_reactions.REACTIONS)
    text = (ROOT / "docs" / "reactions.md").read_text()
    assert f"<!-- reactions:fr3 -->\n{live_reactions.table(rows)}\n<!-- /reactions:fr3 -->" in text


def test_the_live_loop_table_is_the_committed_run():
    """docs/live.md's loop-cost table is `python benchmarks/live_loop.py --franka PYTHON --write-docs`'s (wall-clock
    figures: a benchmark, not re-run here), and the committed run has its FR3 rows."""
    live_loop = _benchmark("live_loop")
    doc = json.loads((ROOT / "benchmarks" / "results" / "live_loop.json").read_text())
    assert sum("periods" in r for r in doc["rows"]) == 2
    text = (ROOT / "docs" / "live.md").read_text()
    assert f"<!-- live:loop -->\n{live_loop.table(doc)}\n<!-- /live:loop -->" in text


def test_the_live_tracking_lines_are_the_committed_run():
    """docs/live.md's 30 s tracking on the franka-sim FR3 is `python benchmarks/live_tracking.py --franka PYTHON
    --write-docs`'s (wall-clock paced: a benchmark, not re-run here), and that run tracked all 7 joints."""
    live_tracking = _benchmark("live_tracking")
    doc = json.loads((ROOT / "benchmarks" / "results" / "live_tracking.json").read_text())
    assert len(doc["result"]["tracking_rms"]) == 7 and doc["result"]["trajectory_s"] == 30
    text = (ROOT / "docs" / "live.md").read_text()
    assert f"<!-- live:tracking -->\n{live_tracking.table(doc)}\n<!-- /live:tracking -->" in text


def test_the_fr3_friction_floor_table_is_the_committed_run():
    """docs/live.md's joint-7 floor is `python benchmarks/fr3_friction_floor.py DIR --franka PYTHON --write-docs`'s on a
    bring-up test's recordings (not kept: a benchmark, not re-run here), and it says what the docs say: the plant's
    own parameters in nsmo's structure miss 10 % on joint 7 only, MuJoCo's friction force in their place 5 % nowhere,
    and the stick-slip law's identification, with MuJoCo's lead, 10 % nowhere, its friction and rotor inertia as
    docs/live.md says."""
    fr3_friction_floor = _benchmark("fr3_friction_floor")
    doc = json.loads((ROOT / "benchmarks" / "results" / "fr3_friction_floor.json").read_text())
    text = (ROOT / "docs" / "live.md").read_text()
    assert f"<!-- live:friction-floor -->\n{fr3_friction_floor.table(doc)}\n<!-- /live:friction-floor -->" in text
    structure, mujoco = doc["plant_in_nsmo_structure"], doc["plant_with_mujoco_friction"]
    assert structure[6] > 0.1 and max(structure[:6]) < 0.1 and max(mujoco) < 0.05
    assert max(doc["identified_stick_slip"]) <= 0.1 and doc["stick_lead"] == [0.01] * 7
    found = doc["over_plant"]["stick_slip"]                # its Coulomb levels to 1 %, joints 3-7 to 18 %
    assert np.allclose(found["coulomb"], 1.0, atol=0.01)
    assert np.allclose(found["viscous"][2:], 1.0, atol=0.18) and np.allclose(found["armature"][2:], 1.0, atol=0.18)


def test_paper_results_tables_hold_a_fresh_run():
    """README's and docs/scenarios.md's paper-2dof tables equal `python docs/make_tables.py` output, within
    3 ms / 3 % (CPUs round floating point a little differently)."""
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import make_tables
    finally:
        sys.path.pop(0)
    m = make_tables.metrics()
    for fresh, path in ((make_tables.readme_table(m), ROOT / "README.md"),
                        (make_tables.docs_table(m), ROOT / "docs" / "scenarios.md")):
        text = path.read_text()
        first = fresh.splitlines()[0]
        assert first in text, path
        start = text.index(first)
        committed = text[start:start + len(fresh) + 40].splitlines()[:len(fresh.splitlines())]
        for want, got in zip(fresh.splitlines(), committed):
            a, b = make_tables.numbers(want), make_tables.numbers(got)
            assert len(a) == len(b), (want, got)
            for x, y in zip(a, b):               # integers are latencies in ms: ±3 ms; decimals ±3 % (+ rounding)
                tol = 3 if isinstance(x, int) else 0.03 * abs(x) + 0.011
                assert abs(x - y) <= tol, f"{path.name}: {got!r} vs fresh {want!r}"


def test_testing_md_holds_the_committed_mutation_report():
    """docs/testing.md's score table and equivalent list are `tools/mutation.py --write-docs docs/mutation.json`'s."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import mutation
    finally:
        sys.path.pop(0)
    report = json.loads((ROOT / "docs" / "mutation.json").read_text())
    assert mutation.write_docs(report) == (ROOT / "docs" / "testing.md").read_text()
    assert report["total"]["score"] >= 0.9


def test_readme_python_runs_verbatim():
    """Every ```python block of the README runs as written, after `import nsmo` alone (no hidden set-up)."""
    import re

    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)
    assert blocks
    for code in blocks:
        namespace: dict = {}
        exec(compile(code, "README.md", "exec"), namespace)
        assert namespace["cycle"].n == namespace["robot"].n == 7


def test_readme_new_scenario_row_runs_verbatim(tmp_path):
    """Issue 27 item 1: the README's `new-scenario` row, as written, on a URDF of the user's (here the paper arm's,
    copied as ARM.urdf without a sidecar): the scenario lands beside it as ARM-scenario.toml, names the URDF
    relative to itself, and runs."""
    import os
    import re
    import shutil
    import subprocess

    row = next(line for line in (ROOT / "README.md").read_text().splitlines() if "`nsmo new-scenario" in line)
    command = re.search(r"`(nsmo new-scenario [^`]+)`", row).group(1)
    assert "ARM.urdf" in command and "--scenario ARM-scenario.toml" in command
    shutil.copy(ROOT / "urdf" / "paper_2dof.urdf", tmp_path / "ARM.urdf")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}   # the venv's nsmo
    proc = subprocess.run(["bash", "-c", command], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "ARM-scenario.toml").read_text()
    assert 'robot = "ARM.urdf"' in text and "An nsmo scenario (not a robot sidecar)" in text
    assert not (tmp_path / "ARM.toml").exists()
    metrics = json.loads(next(tmp_path.glob("nsmo-run-*/metrics.json")).read_text())
    assert all(e["detected"] for e in metrics["runs"]["protected"]["events"])


def test_logs_md_stamp_jitter_table_is_a_fresh_run():
    """docs/logs.md's jitter table equals `python benchmarks/stamp_jitter.py` now (deterministic, a few seconds):
    the jitter raises the flagged time only where the stamps are not the sampling instants, and `auto` removes it
    for periodic samples."""
    stamp_jitter = _benchmark("stamp_jitter")
    out = stamp_jitter.run()
    committed = json.loads((ROOT / "benchmarks" / "results" / "stamp_jitter.json").read_text())
    intel = json.loads((ROOT / "benchmarks" / "results" / "x86_v4" / "stamp_jitter.json").read_text())
    assert f"<!-- stamp_jitter -->\n{stamp_jitter.table(committed)}\n<!-- /stamp_jitter -->" in (
        ROOT / "docs" / "logs.md").read_text()
    # a fresh run is the committed table (an AMD EPYC's) or an Intel Xeon's: flag seconds follow the CPU's last bits
    assert stamp_jitter.table(out) in (stamp_jitter.table(committed), stamp_jitter.table(intel))
    worst = out["rows"][-1]
    assert worst["stamps_measured_flagged_s"] > 5 * out["rows"][0]["stamps_measured_flagged_s"]
    assert worst["stamps_auto_flagged_s"] == out["rows"][0]["stamps_auto_flagged_s"]


def test_the_dynamic_bands_ceiling_is_what_the_docs_say():
    """Issue 27 item 9: "capped at the static threshold" did not hold where τ_0 is above it (a centred band's
    floor); the docs now say τ_cap = max(static, τ_0), which is what calibrate writes."""
    from nsmo.detect.calibration import Calibration

    fields = {f: np.zeros(2) for f in Calibration.__dataclass_fields__ if f not in ("duration", "notes")}
    cal = Calibration(**{**fields, "tau_s": np.array([0.0229, 0.5]), "tau_0": np.array([0.0270, 0.1]),
                         "duration": 1.0})
    np.testing.assert_array_equal(cal.tau_cap, [0.0270, 0.5])
    for doc in ("python.md", "bringup.md"):
        text = (ROOT / "docs" / doc).read_text()
        assert "(capped at the static threshold, or at τ_0 where the band's floor is higher" in text, doc


def test_testing_md_names_where_the_kernels_are_cached():
    """Issue 27 item 9: docs/testing.md said `__pycache__`; the cache is NUMBA_CACHE_DIR as nsmo sets it."""
    import os

    import nsmo._numba  # noqa: F401  (sets NUMBA_CACHE_DIR)

    text = (ROOT / "docs" / "testing.md").read_text()
    assert "`__pycache__`" not in text and "`~/.cache/nsmo/numba`" in text
    if "XDG_CACHE_HOME" not in os.environ and os.environ["NUMBA_CACHE_DIR"].startswith(str(Path.home())):
        from nsmo._cache import kernels_tag

        assert os.environ["NUMBA_CACHE_DIR"] == str(Path.home() / ".cache" / "nsmo" / "numba" / kernels_tag())


def test_benchmarks_md_tables_hold_the_committed_json_and_a_fresh_quality_run():
    """Issue 27 item 9: docs/benchmarks.md's speed block is `python benchmarks/bench_tables.py` of the committed
    bench.json (with the machine it was measured on), and its detection-quality tables equal a fresh
    `nsmo.report.bench.quality()` (deterministic; about 10 s)."""
    bench_tables = _benchmark("bench_tables")
    from nsmo.report.bench import quality

    doc = json.loads((ROOT / "benchmarks" / "results" / "bench.json").read_text())
    text = (ROOT / "docs" / "benchmarks.md").read_text()
    assert f"<!-- bench:speed -->\n{bench_tables.speed_markdown(doc)}\n<!-- /bench:speed -->" in text
    assert "Machine of the speed figures: " in bench_tables.speed_markdown(doc)
    assert f"<!-- bench:quality -->\n{bench_tables.quality_markdown(doc['quality'])}\n<!-- /bench:quality -->" in text
    intel = json.loads((ROOT / "benchmarks" / "results" / "x86_v4" / "bench_quality.json").read_text())
    # a fresh run is the committed tables (an AMD EPYC's) or an Intel Xeon's (docs/testing.md)
    fresh = bench_tables.quality_markdown(quality())
    assert fresh in (bench_tables.quality_markdown(doc["quality"]), bench_tables.quality_markdown(intel))


def test_bringup_rtde_sketch_paces_at_the_controllers_rate():
    """Issue 27 item 9: the UR RTDE sketch used dt = 1e-3; ur_rtde paces at 500 Hz on e-Series, 125 Hz on CB3."""
    text = (ROOT / "docs" / "bringup.md").read_text()
    sketch = text[text.index("robot = nsmo.load_robot(\"my-arm-id/my_arm_identified.urdf\")"):]
    assert "dt = 1 / 500" in sketch[:400] and "CB3 125 Hz" in sketch[:400] and "dt = 1e-3" not in sketch[:2000]


@pytest.mark.parametrize("script, marker", [("hold_push", "hold_push:table"), ("friction_terms", "friction-terms")])
def test_bringup_tables_are_the_committed_runs(script, marker):
    """docs/bringup.md's "Holding still" and friction-term tables are `python benchmarks/SCRIPT.py`'s results."""
    import importlib.util
    import json

    root = Path(__file__).resolve().parent.parent
    spec = importlib.util.spec_from_file_location(script, root / "benchmarks" / f"{script}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    table = mod.table(json.loads((root / "benchmarks" / "results" / f"{script}.json").read_text()))
    assert f"<!-- {marker} -->\n{table}\n<!-- /{marker} -->" in (root / "docs" / "bringup.md").read_text()


def test_the_hold_push_encoder_floor_is_a_fresh_run():
    """benchmarks/results/hold_push.json's smallest push that moves the encoders on the upper arm, held: a fresh run
    of the benchmark's own scenario (the model identified again) moves them there and not 2 % below. This also keeps
    the committed table from going stale when the identification changes (it once had)."""
    import importlib.util
    import json
    import tempfile

    from nsmo.sim import load_scenario
    from nsmo.sweep.prepare import identify_plant

    root = Path(__file__).resolve().parent.parent
    spec = importlib.util.spec_from_file_location("hold_push", root / "benchmarks" / "hold_push.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    floors = [json.loads((root / "benchmarks" / "results" / sub / "hold_push.json").read_text())["places"][
        "upper arm, holding"]["encoders_N"] for sub in (".", "x86_v4")]    # an AMD EPYC's, an Intel Xeon's
    with tempfile.TemporaryDirectory() as tmp:
        sc = load_scenario(mod.SCENARIO, model=str(identify_plant(load_scenario(mod.SCENARIO), Path(tmp))))
        place = mod.PLACES[0]
        # the floor the committed run found, or the Intel Xeon's (the CPU's last bits move a stuck joint's breakaway)
        assert any(mod.moves(sc, place, f) and not mod.moves(sc, place, f / 1.021) for f in floors), floors
