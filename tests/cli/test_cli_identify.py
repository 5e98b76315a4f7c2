"""`nsmo` commands of identify/ run end to end (moved from tests/identify/test_identify.py)."""

import numpy as np
import pytest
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


def test_excite_starts_inside_the_limits_where_neutral_is_outside_them(tmp_path, capsys):
    """Issue 27 item 8: an FR3's neutral pose is outside the limits of joints 4 and 6, and `nsmo excite` without
    --pose failed; now it starts at neutral with such joints in the middle of their range, and says so (here a
    3-joint arm whose joint 2 cannot reach 0)."""
    from nsmo.cli import main
    from nsmo.identify.excite import start_pose

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_three_joint_urdf(lower2=-3.0, upper2=-0.1))
    import nsmo

    robot = nsmo.load_robot(str(urdf))
    q0, moved = start_pose(robot)
    assert moved == ["j2"] and q0[1] == pytest.approx(-1.55) and q0[0] == 0.0 and q0[2] == 0.0
    assert main(["excite", str(urdf), "--duration", "4", "--harmonics", "2", "--iterations", "2",
                 "--out", str(tmp_path / "e.csv")]) == 0
    out = capsys.readouterr().out
    assert "start pose [0.0, -1.55, 0.0]: neutral, the middle of the range on ['j2']" in out


def _three_joint_urdf(lower2: float, upper2: float) -> str:
    def link(name):
        return (f'<link name="{name}"><inertial><mass value="1"/><origin xyz="0.1 0 0"/><inertia ixx="0.01" ixy="0" '
                'ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')

    def joint(name, parent, child, lo, hi):
        return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                f'<origin xyz="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="{lo}" upper="{hi}" effort="50" '
                'velocity="2"/></joint>')

    return ('<robot name="arm3"><link name="base"/>' + link("l1") + link("l2") + link("l3")
            + joint("j1", "base", "l1", -3, 3) + joint("j2", "l1", "l2", lower2, upper2) + joint("j3", "l2", "l3", -3, 3)
            + "</robot>")


def test_identify_refuses_a_bad_stick_lead_and_a_log_without_velocities(tmp_path, capsys):
    """`--stick-lead` takes 'auto' or non-negative seconds, and needs the logs' velocity columns: each refusal names
    what was wrong, exits 2 and writes nothing."""
    from nsmo.cli import main
    from nsmo.io import write_csv

    t = np.arange(3000) * 1e-3
    q = np.column_stack([0.5 * np.sin(2 * t), 0.3 * np.sin(3 * t + 1)])
    write_csv(JointLog(t, q, ("joint1", "joint2"), tau=np.cos(q)), tmp_path / "no_v.csv")
    base = ["identify", str(tmp_path / "no_v.csv"), "--robot", "paper_2dof", "--out", str(tmp_path / "id")]
    for lead, said in (("fast", "--stick-lead 'fast'"), ("-0.01", "stick_lead"), ("0.01,0.02,0.03", "stick_lead"),
                       ("0.01", "velocity columns")):
        assert main(base + ["--stick-lead", lead]) == 2
        assert said in capsys.readouterr().err, lead
        assert not (tmp_path / "id").exists()
