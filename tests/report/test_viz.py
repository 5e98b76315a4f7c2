"""Visualization: the HTML replay drawn by a real (headless) Chromium, figures, no server unless asked."""

import os
import shutil
import subprocess
import tempfile

import matplotlib.image as mpimg
import numpy as np
import pytest

import nsmo
from nsmo.report.viz import SceneRecorder, run_replay, show_configuration, write_replay_html
from nsmo.sim import load_scenario, run_scenario

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(url: str, out: str) -> np.ndarray:
    """A 900 x 700 screenshot of ``url`` by headless Chromium (software WebGL), as an RGB float array."""
    profile = tempfile.mkdtemp(prefix="nsmo-chrome-")
    try:
        subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--enable-unsafe-swiftshader", "--use-angle=swiftshader", f"--user-data-dir={profile}",
             "--window-size=900,700", "--virtual-time-budget=10000", f"--screenshot={out}", url],
            check=True, capture_output=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    return mpimg.imread(out)[..., :3]


needs_chromium = pytest.mark.skipif(CHROMIUM is None and not os.environ.get("CI"),
                                    reason="Chromium not installed (.ci/run installs it)")


def orange_mask(img):
    """The paper arm's link 2 is orange (0.95, 0.55, 0.15): far from the blue sky background."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 0.7) & (r - b > 0.35) & (g > 0.3)


def red_mask(img):
    """A disturbance bar with tau_d_hat > 0 (0.88, 0.09, 0.09), shaded."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 0.6) & (g < 0.25) & (b < 0.25)


def violet_mask(img):
    """A disturbance bar with tau_d_hat < 0 (0.45, 0.1, 0.9), shaded."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (b > 0.6) & (r > 0.3) & (r < 0.6) & (g < 0.25)


def white_mask(img):
    """Panda's white shells: bright and grey, unlike the blue background."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 0.75) & (g > 0.75) & (b > 0.75) & (np.abs(r - b) < 0.12)


def _replay(tmp_path, scenario, duration, name):
    sc = load_scenario(scenario)
    sc = sc.replace(duration=duration)
    log = run_scenario(sc, protected=True)
    return write_replay_html(sc.robot, run_replay(log), tmp_path / name), log


@needs_chromium
def test_paper_arm_replay_is_drawn_and_moves(tmp_path):
    assert CHROMIUM, "Chromium is required in CI"
    html, log = _replay(tmp_path, "paper-2dof", 3.0, "replay.html")
    import re

    text = html.read_text()
    # Self-contained: no script, stylesheet or image is fetched from anywhere.
    assert not re.search(r"<(script|link|img)[^>]*(src|href)=", text)
    a = screenshot(html.as_uri() + "#t=0.2", str(tmp_path / "a.png"))
    b = screenshot(html.as_uri() + "#t=2.5", str(tmp_path / "b.png"))
    assert a.shape[:2] == (700, 900)
    ma, mb = orange_mask(a), orange_mask(b)
    # The arm is drawn (hundreds of orange pixels of link 2) near the middle of the view ...
    assert ma.sum() > 300 and mb.sum() > 300
    ys, xs = np.nonzero(ma)
    assert 150 < xs.mean() < 750 and 150 < ys.mean() < 650
    # ... and it has moved between the two replay times (q2 went from 0.1 to 1.5 rad).
    assert (ma ^ mb).sum() > 0.3 * ma.sum()


@needs_chromium
def test_disturbance_bars_take_the_sign_colour_of_their_frame(tmp_path):
    """Issue 27 item 3: the bars kept frame 0's colour (the colour track animated the shaft's group, not its mesh).
    During the rope pull (1.65 s) joint 1 is flagged with tau_d_hat < 0: a violet bar; during the ball hit (5.06 s)
    both joints are flagged with tau_d_hat > 0: red bars, and no violet."""
    assert CHROMIUM, "Chromium is required in CI"
    html, log = _replay(tmp_path, "paper-2dof", 5.3, "replay.html")
    for t, sign in ((1.65, -1), (5.06, +1)):
        i = int(np.searchsorted(log.t, t))
        assert log.flags[i, 0] and np.sign(log.tau_d_hat[i, 0]) == sign
    img = screenshot(html.as_uri() + "#t=1.65", str(tmp_path / "rope.png"))
    assert violet_mask(img).sum() > 200            # (the taut rope is red too: only the violet is counted here)
    img = screenshot(html.as_uri() + "#t=5.06", str(tmp_path / "ball.png"))
    red, violet = red_mask(img).sum(), violet_mask(img).sum()
    assert red > 400 and violet < 0.05 * red


@needs_chromium
def test_panda_replay_with_meshes(tmp_path):
    assert CHROMIUM, "Chromium is required in CI"
    html, _ = _replay(tmp_path, "panda-rope-ball", 3.2, "panda.html")
    assert html.stat().st_size < 7e6              # each mesh once (no collision copy), gzip-compressed: was 30 MB
    a = screenshot(html.as_uri() + "#t=0.5", str(tmp_path / "a.png"))
    b = screenshot(html.as_uri() + "#t=3.1", str(tmp_path / "b.png"))
    wa, wb = white_mask(a), white_mask(b)
    assert wa.sum() > 1500 and wb.sum() > 1500      # the white mesh shells are drawn
    assert (wa ^ wb).sum() > 200                      # and the arm moved


@needs_chromium
def test_ur5_replay_is_small_self_contained_and_drawn(tmp_path):
    """The UR5 replay was 20 MB (its DAE meshes twice, as visuals and as collisions, in base64 text): now each mesh
    once, the commands gzip-compressed, under 5 MB; still one file that fetches nothing, and drawn."""
    import base64
    import gzip
    import re
    import struct

    html, _ = _replay(tmp_path, "ur5-model-error", 1.0, "ur5.html")
    text = html.read_text()
    assert html.stat().st_size < 5e6 and not re.search(r"<(script|link|img)[^>]*(src|href)=", text)
    blob = gzip.decompress(base64.b64decode(re.search(r'NSMO_DATA = "([^"]+)"', text).group(1)))
    paths, off = [], 0
    while off < len(blob):                                         # the length-prefixed commands decode in order
        (n,) = struct.unpack(">I", blob[off:off + 4])
        paths.append(blob[off + 4:off + 4 + n])
        off += 4 + n
    assert off == len(blob) and len(paths) > 20
    assert not any(b"/collisions/" in c for c in paths) and sum(b"/visuals/" in c for c in paths) >= 6
    assert any(b"/meshcat/floor" in c and b"LineSegments" in c for c in paths)     # a floor grid sized to the robot
    img = screenshot(html.as_uri() + "#t=0.5", str(tmp_path / "ur5.png"))
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    grey = (np.abs(r - g) < 0.08) & (np.abs(g - b) < 0.08) & (r > 0.15)    # UR5's grey links; the sky is blue
    assert grey.sum() > 5000


def test_no_server_unless_asked(tmp_path, monkeypatch, paper_arm):
    import meshcat.visualizer

    def refuse(*a, **k):
        raise AssertionError("a meshcat server was started")

    monkeypatch.setattr(meshcat.visualizer, "ViewerWindow", refuse)
    sc = load_scenario("paper-2dof")
    sc = sc.replace(duration=0.5)
    log = run_scenario(sc)
    write_replay_html(sc.robot, run_replay(log), tmp_path / "r.html")     # recording only
    rec = SceneRecorder()
    show_configuration(paper_arm, [0.3, 0.5], vis=meshcat.Visualizer(window=rec))
    assert len(rec.commands) > 5
    with pytest.raises(AssertionError, match="server was started"):
        show_configuration(paper_arm)   # without a visualizer, it would start one


def test_scene_of_robot_with_missing_meshes(tmp_path):
    """A URDF whose meshes are missing is drawn with primitives (capsules between its joints)."""
    import meshcat

    urdf = tmp_path / "arm.urdf"
    urdf.write_text("""<robot name="arm"><link name="base"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
        <limit lower="-3" upper="3" effort="5" velocity="3"/></joint>
      <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
        <visual><geometry><mesh filename="meshes/gone.stl"/></geometry></visual></link>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.2 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="5" velocity="3"/></joint>
      <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
    </robot>""")
    with pytest.warns(nsmo.MissingMeshWarning):
        robot = nsmo.Robot.from_urdf(urdf)
    rec = SceneRecorder()
    with pytest.warns(UserWarning, match="1 visual mesh"):
        show_configuration(robot, [0.2, 0.4], vis=meshcat.Visualizer(window=rec))
    assert any(b"capsule" in c.lower() or b"Cylinder" in c for c in rec.commands)


def green_mask(img):
    """The true contact's point and arrow (0.12, 0.63, 0.24), shaded."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (g > 0.4) & (g - r > 0.25) & (g - b > 0.2)


@needs_chromium
def test_the_isolated_contact_is_drawn_beside_the_true_one(tmp_path):
    """A 60 N push on the UR5's wrist: during it the replay draws the contact isolated from τ̂_d (orange) and the
    simulator's (green), each a point and an arrow; before it neither."""
    assert CHROMIUM, "Chromium is required in CI"
    from nsmo.model.surface import link_segment
    from nsmo.report.metrics import scenario_metrics
    from nsmo.sim import run_experiment
    from nsmo.sim.environment import Push

    ur5 = nsmo.load_robot("ur5")
    push = Push(name="push", frame="wrist_3_link", start=1.0, end=1.2, force=60.0, direction=[1.0, 0.0, 0.0],
                segment=link_segment(ur5, "wrist_3_link"), at=0.5, radius=0.05, across=True)
    sc = load_scenario("ur5-model-error").replace(duration=1.4, plant_robot=None, friction=None, events=(push,))
    sc = sc.replace(protection=sc.protection.replace(tau_s=0.5, strategy=1))
    runs = run_experiment(sc)
    metrics = scenario_metrics(sc, runs.protected, runs.unprotected, sc.protection.tau_s)
    contact = metrics["runs"]["protected"]["events"][0]["contact"]
    assert contact["link"] == "wrist_3_link" and contact["truth"]["point_m"] < 0.02
    rep = run_replay(runs.protected, metrics)
    assert len(rep.isolated) == 1
    html = write_replay_html(sc.robot, rep, tmp_path / "replay.html")
    during = screenshot(html.as_uri() + "#t=1.1", str(tmp_path / "during.png"))
    before = screenshot(html.as_uri() + "#t=0.5", str(tmp_path / "before.png"))
    assert orange_mask(during).sum() > 40                # (where they agree, the orange sleeve covers the green)
    assert orange_mask(before).sum() < 5 and green_mask(before).sum() < 5
    truth = write_replay_html(sc.robot, rep._replace(isolated=()), tmp_path / "truth.html")
    only = screenshot(truth.as_uri() + "#t=1.1", str(tmp_path / "truth.png"))
    assert green_mask(only).sum() > 40 and orange_mask(only).sum() < 5
