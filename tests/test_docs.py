"""Committed tables equal the runs they come from."""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_bringup_table_is_the_committed_run():
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        import bringup
    finally:
        sys.path.pop(0)
    text = (ROOT / "docs" / "bringup.md").read_text()
    for name, tab in bringup.doc_tables().items():                   # `python benchmarks/bringup.py --write-docs`
        assert f"<!-- bringup:{name} -->\n{tab}\n<!-- /bringup:{name} -->" in text, name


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
