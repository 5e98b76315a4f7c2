"""`nsmo` commands of model/ run end to end (moved from tests/model/test_robot.py)."""

import warnings
import pytest
import nsmo
from nsmo.model import Robot
from _shared import CART_POLE


def test_prismatic_units_in_figures_and_info(tmp_path, capsys):
    """A prismatic joint is in m, m/s and N everywhere: Robot.units, `nsmo info`, the figures' labels."""
    from nsmo.cli import main

    path = tmp_path / "cart_pole.urdf"
    path.write_text(CART_POLE.format(mc=1.5, mp=0.4, l=0.6, I=0.003))
    with pytest.warns(nsmo.MissingMeshWarning):
        robot = Robot.from_urdf(path)
    assert robot.units[0] == {"q": "m", "v": "m/s", "tau": "N"} and robot.units[1]["tau"] == "N m"

    with warnings.catch_warnings():
        warnings.simplefilter("error", nsmo.MissingMeshWarning)          # once per file: not again
        assert main(["info", str(path)]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.strip().startswith("slide"))
    assert "[-2, 2] m" in line and "m/s" in line and "100 N " in line and "N m" not in line


def test_a_missing_mesh_is_one_line_once(tmp_path):
    """`nsmo info` on a URDF with a missing mesh: one 'nsmo: warning:' line naming the file, no Python source lines."""
    import subprocess
    import sys

    path = tmp_path / "cp.urdf"
    path.write_text(CART_POLE.format(mc=1.5, mp=0.4, l=0.6, I=0.003))
    proc = subprocess.run([sys.executable, "-m", "nsmo.cli", "info", str(path)], capture_output=True, text=True)
    assert proc.returncode == 0
    lines = [x for x in proc.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("nsmo: warning: ") and "cp.urdf" in lines[0], proc.stderr
    assert "missing_pole.stl" in lines[0]
