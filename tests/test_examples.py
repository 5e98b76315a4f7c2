"""Every script in examples/ runs as a user would run it (a subprocess, from a fresh folder) and prints what its
docstring promises; a new example without a check here fails."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _custom_urdf(out):
    assert "M(q) =" in out and "end effector 'tool'" in out


def _control_loop(out):
    assert "flagged joints [1]" in out
    latency = int(re.search(r"detected (\d+) ms after the push began", out).group(1))
    assert 0 < latency < 100
    assert float(re.search(r"final tracking error ([\d.]+) rad", out).group(1)) < 0.01


def _estimate_from_log(out):
    assert "750 samples at 125 Hz" in out and "capped by the rate" in out
    flagged = re.findall(r"flagged (\w+) from ([\d.]+) s to ([\d.]+) s", out)
    assert [f[0] for f in flagged] == ["shoulder_lift_joint"]              # the pushed joint, and only it
    assert 3.0 < float(flagged[0][1]) < 3.1                               # the push starts at 3 s


def _calibrate_thresholds(out):
    """The demo arm lacks Coulomb friction of 4, 4, 2, 1, 1 N m in its model: the centred band's b_c finds it (to
    10 % on the first five joints), and only the centred band flags the 0.8 N m push on the elbow at 5 s; no
    thresholds flag the held-out contact-free log."""
    b_c = [float(line.split()[-1]) for line in out.splitlines() if line.endswith(tuple("0123456789"))
           and "_joint" in line.split()[0]]
    np.testing.assert_allclose(b_c[:5], [-4.0, -4.0, -2.0, -1.0, -1.0], rtol=0.1)
    lines = dict(re.findall(r"^(\w+) +thresholds: (.*)$", out, flags=re.M))
    assert all(v.startswith("0.000 s false alarms") for v in lines.values()) and len(lines) == 3
    assert lines["static"].endswith("flagged: nothing") and lines["dynamic"].endswith("flagged: nothing")
    assert re.search(r"flagged: elbow_joint at 5\.0\d s$", lines["centred"])


def _paper_2dof(out):
    detected = re.findall(r"^(t\d+ \w+ \w+) +detected after (\d+) ms as '(\w+ \w+)'$", out, flags=re.M)
    assert [d[0] for d in detected] == ["t2 rope pull", "t4 ball hit", "t6 ball hit", "t8 rope pull", "t10 ball hit"]
    assert all(0 < int(d[1]) <= 50 for d in detected)
    assert "replay: paper-2dof-run/replay.html" in out


def _sweep(out):
    assert re.search(r"^48 runs on \d+ process pool workers in [\d.]+ s, 0 failed$", out, flags=re.M)
    found = dict(((o, link), f) for o, link, f in re.findall(r"^(\w+) +(\S+) +detected within 50 ms from (.*)$", out,
                                                          flags=re.M))
    assert len(found) == 9                          # 3 observers x (2 links + all)
    # every observer finds 50 N pushes on either link every time, 10 N ones on link 1, 2 N ones nowhere (the
    # thresholds are about 0.5 N m)
    for o in ("smo", "momentum", "kalman"):
        assert found[(o, "@link:0")] == "50 N (8/8)" and found[(o, "@link:1")] == "10 N (8/8)", o
    assert "report: sweep-example/report.md" in out


def _isolate(out):
    """One flagged interval, the push (1.5–1.7 s), on the right link, resolved, within 3 cm, 20 % and 10°."""
    found = re.findall(r"^flagged ([\d.]+) \.\. ([\d.]+) s: (\w+), .* force ([\d.]+) N, .*, (resolved|unresolved)",
                       out, flags=re.M)
    assert len(found) == 1, out
    start, end, link, force, resolved = found[0]
    assert 1.5 < float(start) < 1.55 and link == "wrist_3_link" and resolved == "resolved"
    assert abs(float(force) / 60.0 - 1) < 0.2
    err, deg = re.search(r"error ([\d.]+) cm, ([\d.]+) deg", out).groups()
    assert float(err) < 3 and float(deg) < 10


def _visualize(out):
    assert re.search(r"wrote paper_2dof-replay\.html: open it in a browser", out)


#: script -> (arguments, check of its output, files it leaves in its folder)
CASES = {
    "load_custom_urdf.py": ((), _custom_urdf, ()),
    "control_loop.py": (("paper_2dof",), _control_loop, ()),
    "estimate_from_log.py": ((), _estimate_from_log, ()),
    "calibrate_thresholds.py": ((), _calibrate_thresholds, ()),
    "paper_2dof.py": (("--no-show",), _paper_2dof, ("paper-2dof-run/metrics.json", "paper-2dof-run/replay.html")),
    "visualize_meshcat.py": (("paper_2dof", "--no-live"), _visualize, ("paper_2dof-replay.html",)),
    "sweep_detection.py": ((), _sweep, ("sweep-example/report.md", "sweep-example/detection.png")),
    "isolate_contact.py": ((), _isolate, ()),
}


def test_every_example_has_a_check():
    assert sorted(CASES) == sorted(p.name for p in EXAMPLES.glob("*.py"))


@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs(script, tmp_path):
    args, check, files = CASES[script]
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True,
                          timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    check(proc.stdout)
    for f in files:
        assert (tmp_path / f).stat().st_size > 0, f
