"""The bundled sweeps' committed results: docs/sweeps.md's and docs/isolation.md's tables are theirs, and their rows are
what a fresh run of the same index gives (the runs are deterministic; benchmarks/sweep_docs.py and
benchmarks/isolation.py say how they were made)."""

import dataclasses
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from nsmo.report.sweep import read_rows, sweep_summary
from nsmo.sweep import evaluate_run, load_sweep

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results"
SWEEPS = ("ur5-detection", "ur5-detection-nominal", "ur5-isolation", "panda-isolation", "ur5-isolation-ball")


def _docs_module(name: str = "sweep_docs"):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", SWEEPS)
def test_results_belong_to_the_bundled_file_and_are_complete(name):
    folder = RESULTS / name
    meta = json.loads((folder / "sweep.json").read_text())
    sweep = load_sweep(name)
    assert meta["fingerprint"] == sweep.fingerprint() and meta["runs"] == sweep.runs
    rows = read_rows(folder)
    assert rows["index"].tolist() == list(range(sweep.runs)) and (rows["error"] == "").all()
    summary = json.loads((folder / "summary.json").read_text())
    fresh = sweep_summary(rows, meta)
    assert {k: summary[k] for k in fresh} == json.loads(json.dumps(fresh))


def test_docs_tables_are_the_results():
    text = (ROOT / "docs" / "sweeps.md").read_text()
    for key, body in _docs_module().sections().items():
        assert f"<!-- sweep:{key} -->\n{body}\n<!-- /sweep:{key} -->" in text, key
    text = (ROOT / "docs" / "isolation.md").read_text()
    for key, body in _docs_module("isolation").sections().items():
        assert f"<!-- {key} -->\n{body}\n<!-- /{key} -->" in text, key


@pytest.mark.parametrize("name, index", [("ur5-detection", 0), ("ur5-detection", 911), ("ur5-detection", 1799),
                                         ("ur5-detection-nominal", 433), ("ur5-isolation", 11),
                                         ("ur5-isolation", 208), ("panda-isolation", 9), ("ur5-isolation-ball", 7)])
def test_committed_rows_are_fresh_runs(name, index):
    folder = RESULTS / name
    meta = json.loads((folder / "sweep.json").read_text())
    sweep = load_sweep(name)
    if meta["model"] is not None:
        sweep = dataclasses.replace(sweep, model=str(folder / meta["model"]))
    row = evaluate_run(sweep, meta["thresholds"], index)
    rows = read_rows(folder)
    for k, v in row.items():
        if k == "wall_s":
            continue
        old = rows[k][index]
        if isinstance(v, str) and v.startswith("["):         # a vector (a direction): its numbers, not their digits
            np.testing.assert_allclose(json.loads(v), json.loads(old), rtol=1e-9, atol=1e-12, err_msg=k)
        elif isinstance(v, str):
            assert old == v, k
        else:
            np.testing.assert_allclose(v, old, rtol=1e-6, atol=1e-9, err_msg=k)


def test_the_isolation_bound_in_the_docs_is_its_results():
    mod = _docs_module("isolation_bound")
    text = (ROOT / "docs" / "isolation.md").read_text()
    for key, body in mod.sections().items():
        assert f"<!-- {key} -->\n{body}\n<!-- /{key} -->" in text, key


def test_the_isolation_bound_counts_a_tie_once():
    """Two contacts whose links tie (within ε σ per sample) count once whatever their true links: the oracle names
    one link per tie set; a contact whose link alone fits best counts when it is the true one."""
    bound = _docs_module("isolation_bound").bound
    nan = float("nan")
    tied = [{"link": 2, "samples": 10, "costs": [nan, nan, 1.0, 1.5, 30.0, 40.0]},
            {"link": 3, "samples": 10, "costs": [nan, nan, 2.0, 1.0, 30.0, 40.0]}]
    alone = [{"link": 4, "samples": 10, "costs": [nan, nan, 50.0, 50.0, 1.0, 30.0]},
             {"link": 5, "samples": 10, "costs": [nan, nan, 50.0, 50.0, 1.0, 30.0]}]   # the wrong link fits best
    score, groups = bound(tied + alone, "costs", 1.0)
    assert score == 2 and groups[(2, 3)] == {2: 1, 3: 1} and groups[(4,)] == {4: 1, 5: 1}
    assert bound(tied, "costs", 0.1)[0] == 2                  # a tighter ε splits the tie: each fits its own best


@pytest.mark.parametrize("name, index", [("ur5-isolation", 208), ("panda-isolation", 9)])
def test_the_isolation_bound_rows_are_fresh_runs(name, index):
    mod = _docs_module("isolation_bound")
    committed = {r["index"]: r for r in json.loads(mod.JSON.read_text())["sweeps"][name]}
    assert index in committed
    sweep, meta = mod.committed_sweep(name)
    fresh = mod.contact(sweep, meta, index)
    # the committed row (an AMD EPYC's) or an Intel Xeon's: a contact's costs follow the CPU's last bits (docs/testing.md)
    intel = json.loads((RESULTS / "x86_v4" / "isolation_bound_rows.json").read_text())[name]
    olds = [committed[index], next(r for r in intel if r["index"] == index)]

    def differs(old):
        assert fresh.keys() == old.keys()
        return [k for k, v in fresh.items() if not (
            np.allclose(np.array(v, dtype=float), np.array(old[k], dtype=float), rtol=1e-6, atol=1e-6, equal_nan=True)
            if isinstance(v, list) else v == old[k])]

    assert not differs(olds[0]) or not differs(olds[1]), differs(olds[0])
