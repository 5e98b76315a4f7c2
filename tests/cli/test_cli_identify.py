"""`nsmo` commands of identify/ run end to end (moved from tests/identify/test_identify.py)."""

import numpy as np
from nsmo.io import JointLog


def test_excitation_text_against_a_singular_sinusoid(paper_arm):
    """Issue 27 item 6: a single sinusoid whose regressor is singular is said to be so, not "7.34e+15 times"."""
    from nsmo.identify.excite import excite
    from nsmo.report.identification import excitation_text

    traj, cond = excite(paper_arm, 4.0, harmonics=3, q0=np.array([0.3, 0.5]), iterations=3)
    text = excitation_text(paper_arm, traj, cond, 7.34e15 * cond, "t.csv", 1000.0)
    assert "cannot identify every base parameter" in text and "e+15 times" not in text
    assert "times lower" in excitation_text(paper_arm, traj, cond, 40.0 * cond, "t.csv", 1000.0)


def test_cli_excite_and_identify(tmp_path, capsys):
    from nsmo.cli import main

    assert main(["excite", "paper_2dof", "--duration", "6", "--harmonics", "3", "--iterations", "5",
                 "--out", str(tmp_path / "t.csv")]) == 0
    out = capsys.readouterr().out
    assert "a single-frequency sinusoid within the same bounds cannot identify" in out and "e+15 times" not in out
    assert "kind = \"trajectory\"" in out
    header = (tmp_path / "t.csv").read_text().splitlines()[0]
    assert header == "t,q.joint1,q.joint2,v.joint1,v.joint2,a.joint1,a.joint2"
    log = JointLog(np.arange(50) * 0.01, np.zeros((50, 2)), ("joint1", "joint2"), tau=np.zeros((50, 2)))
    from nsmo.io import write_csv

    write_csv(log, tmp_path / "still.csv")
    assert main(["identify", str(tmp_path / "still.csv"), "--robot", "paper_2dof", "--out", str(tmp_path / "id")]) == 2
    assert "too short to filter" in capsys.readouterr().err and not (tmp_path / "id").exists()
