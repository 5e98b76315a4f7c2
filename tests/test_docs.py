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
    out = json.loads((ROOT / "benchmarks" / "results" / "bringup.json").read_text())
    assert bringup.table(out) in (ROOT / "docs" / "bringup.md").read_text()
