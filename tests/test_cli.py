"""Command line: listing, and errors as a message with exit status 2 (no traceback)."""

import subprocess
import sys

from nsmo.cli import main
from nsmo.robots import CATALOG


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
