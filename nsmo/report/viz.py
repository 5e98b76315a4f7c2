"""Meshcat views of a robot and of a run: a live viewer, and a self-contained HTML replay.

* :func:`show_configuration` — one configuration in a live meshcat viewer (notebooks:
  ``vis.jupyter_cell()``).
* :func:`live_replay` — a run streamed to a live viewer at a chosen playback speed
  (starts meshcat's local server and prints its URL).
* :func:`write_replay_html` — the run as one HTML file that opens in a browser with
  no server and no network: meshcat's viewer script and every drawing command are
  inlined. Open ``replay.html#t=3.2`` to start paused at t = 3.2 s.

The scene: the robot (its URDF meshes where they exist, primitives otherwise,
through Pinocchio's meshcat visualizer), the nominal reference pose as a
translucent ghost (capsules between the joints), each rope as a line coloured by its tension (grey slack → red at
the run's peak), each ball (magenta), a floor grid sized to the robot, and a red arrow along the axis of each
joint while its disturbance flag is up, on the axis' positive side and clear of the joint's body (where it is
seen), red for τ̂_d > 0 and violet for τ̂_d < 0, its length proportional to |τ̂_d| (at least 6 % of the scene, so
a small torque is still seen).

Nothing here runs unless asked: importing :mod:`nsmo` starts no server and opens no port.
"""

from __future__ import annotations

import base64
import html
import time
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from .._checks import as_vector
from .._files import atomic_write_text

__all__ = ["SceneRecorder", "live_replay", "replay_html", "show_configuration", "write_replay_html"]

GHOST_RGBA = [0.35, 0.65, 1.0, 0.25]
BALL_RGB = 0xE0199E          # magenta: no link of the bundled or example robots has it (link 2 of the paper arm is orange)
ARROW_M_PER_NM = 0.05
ARROW_POS_RGB, ARROW_NEG_RGB = (0.88, 0.09, 0.09), (0.45, 0.1, 0.9)   # τ̂_d > 0 red, < 0 violet
#: Contact arrows: metres per newton; the isolated contact orange, the simulator's green.
FORCE_M_PER_N = 0.004
CONTACT_RGB = {"estimate": 0xF08C00, "truth": 0x1FA03C}


class SceneRecorder:
    """A stand-in for meshcat's server connection that keeps the drawing commands in order.

    ``meshcat.Visualizer(window=SceneRecorder())`` draws nothing and opens no port;
    :meth:`html` then writes the scene as a self-contained page.
    """

    def __init__(self):
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        import umsgpack

        self.commands.append(umsgpack.packb(command.lower()))

    def html(self, title: str = "nsmo replay", overlay: str = "") -> str:
        """The page: meshcat's viewer script inlined, then every command, gzip-compressed into one base64 block
        (meshes are text: a UR5 replay shrinks from 20 MB to a few) that the browser inflates with its own
        ``DecompressionStream`` and hands to the viewer in order."""
        import gzip
        import struct

        import meshcat

        js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
        packed = b"".join(struct.pack(">I", len(c)) + c for c in self.commands)
        blob = base64.b64encode(gzip.compress(packed, compresslevel=9, mtime=0)).decode("ascii")
        return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body {{margin: 0;}} #meshcat-pane {{width: 100vw; height: 100vh; overflow: hidden;}}
#nsmo-overlay {{position: absolute; left: 8px; top: 6px; font: 13px sans-serif; color: #fff;
  text-shadow: 0 0 3px #000; pointer-events: none; white-space: pre;}}</style></head>
<body><div id="meshcat-pane"></div><div id="nsmo-overlay">{html.escape(overlay)}</div>
<script>{js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var NSMO_DATA = "{blob}";
(async function () {{
  // The drawing commands: 4-byte big-endian length + msgpack, gzip-compressed, base64.
  const zipped = Uint8Array.from(atob(NSMO_DATA), c => c.charCodeAt(0));
  const stream = new Blob([zipped]).stream().pipeThrough(new DecompressionStream("gzip"));
  const buf = new Uint8Array(await new Response(stream).arrayBuffer());
  const view = new DataView(buf.buffer);
  for (let off = 0; off < buf.length;) {{
    const n = view.getUint32(off);
    viewer.handle_command_bytearray(buf.slice(off + 4, off + 4 + n));
    off += 4 + n;
  }}
  // replay.html#t=SECONDS opens paused at that time (used by the tests, handy for links).
  var m = /t=([0-9.]+)/.exec(window.location.hash);
  if (m) {{ viewer.animator.pause(); viewer.animator.seek(parseFloat(m[1])); }}
  window.nsmoReady = true;
}})();
</script></body></html>
"""


# ---------------------------------------------------------------------------- geometry of the robot


def _visual_models(robot):
    """Pinocchio model and visual GeometryModel matching ``robot.model`` (:meth:`nsmo.Robot.visual_model`); a robot
    with no visual geometry gets capsules between its joint origins."""
    built = robot.visual_model()
    if built is None or len(built[1].geometryObjects) == 0:
        return robot.model, _primitive_geometry(robot.model)
    return built


def _primitive_geometry(model) -> "pin.GeometryModel":
    """Capsules from each joint to its child joints."""
    try:
        import coal as hppfcl  # Pinocchio >= 3.4 ships hpp-fcl as "coal"
    except ImportError:  # pragma: no cover
        import hppfcl

    geom = pin.GeometryModel()
    for j in range(1, model.njoints):
        children = [c for c in range(1, model.njoints) if model.parents[c] == j]
        for c in children or [None]:
            end = model.jointPlacements[c].translation if c is not None else np.array([0.0, 0.0, 0.05])
            length = float(np.linalg.norm(end))
            if length < 1e-6:
                continue
            axis = end / length
            z = np.array([0.0, 0.0, 1.0])
            v = np.cross(z, axis)
            R = np.eye(3) if np.linalg.norm(v) < 1e-9 else pin.exp3(v / np.linalg.norm(v) * np.arccos(np.clip(z @ axis, -1, 1)))
            obj = pin.GeometryObject(f"link{j}_{c}", j, pin.SE3(R, end / 2), hppfcl.Capsule(0.02, length))
            obj.meshColor = np.array([0.6, 0.6, 0.65, 1.0])
            geom.addGeometryObject(obj)
    return geom


def _scene_scale(model) -> float:
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    reach = max([float(np.linalg.norm(f.translation)) for f in data.oMf] + [0.2])
    return 1.1 * reach + 0.1


class _Scene:
    """The drawable objects of a run on one meshcat visualizer (live or recording)."""

    def __init__(self, robot, vis, *, ghost: bool = True, n_ropes: int = 0, n_balls: int = 0,
                 ball_radius=(), camera: bool = True):
        import meshcat.geometry as g
        from pinocchio.visualize import MeshcatVisualizer

        self.vis = vis
        self.robot = robot
        model, geom = _visual_models(robot)
        self.model = model
        self.viz = MeshcatVisualizer(model, None, geom)        # the visuals only: no second copy as collisions
        self.viz.initViewer(viewer=vis)
        self.viz.loadViewerModel(rootNodeName="robot")
        self.ghost = None
        if ghost:
            # Capsules, not the meshes: a ghost needs the pose, not the detail, and meshes would
            # double the size of an HTML replay.
            gg = _primitive_geometry(model)
            self.ghost = MeshcatVisualizer(model, None, gg)
            self.ghost.initViewer(viewer=vis)
            self.ghost.loadViewerModel(rootNodeName="ghost", visual_color=GHOST_RGBA)
        self.data = model.createData()
        for k in range(n_ropes):
            vis[f"rope{k}"].set_object(g.Cylinder(1.0, 0.005), g.MeshLambertMaterial(color=0x888888))
        for k in range(n_balls):
            r = ball_radius[k] if k < len(ball_radius) else 0.04
            vis[f"ball{k}"].set_object(g.Sphere(r), g.MeshLambertMaterial(color=BALL_RGB))
        for i in range(robot.n):
            vis[f"disturbance/joint{i}/shaft"].set_object(g.Cylinder(1.0, 0.008), g.MeshLambertMaterial(color=0xE01818))
        for who, rgb in CONTACT_RGB.items():            # a contact's point and force: isolated (a sleeve) and true
            size = 1.0 if who == "truth" else 2.2          # (thin, inside it), so that both show where they agree
            vis[f"contact/{who}/point"].set_object(g.Sphere(0.008 * size), g.MeshLambertMaterial(color=rgb))
            vis[f"contact/{who}/arrow"].set_object(g.Cylinder(1.0, 0.004 * size), g.MeshLambertMaterial(color=rgb))
        s = _scene_scale(model)
        self._arrow_gap, self._arrow_min = 0.12 * s, 0.06 * s   # arrows start clear of the joint's body, and show
        if camera:
            # The camera node is in meshcat's y-up frame: world (x, y, z) is (x, -z, y) there.
            vis["/Cameras/default/rotated/<object>"].set_property("position", [0.55 * s, 0.85 * s, 0.75 * s])
            vis["/Axes"].set_property("visible", False)
            # A floor grid sized to the robot (meshcat's own 10 m grid shows as a few stray lines far away).
            vis["/Grid"].set_property("visible", False)
            half, step = 1.5 * s, 1.5 * s / 6
            ticks = np.arange(-half, half + 1e-9, step)
            pts = []
            for x in ticks:
                pts += [[x, -half, 0.0], [x, half, 0.0], [-half, x, 0.0], [half, x, 0.0]]
            vis["floor"].set_object(g.LineSegments(g.PointsGeometry(np.array(pts).T),
                                                   g.LineBasicMaterial(color=0x9aa4b0)))
        self._axis_cache = None

    # -- one frame
    def joint_axes(self, q):
        """World position and axis of every actuated joint at q."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        pos, axes = [], []
        for j in range(1, model.njoints):
            iv = model.joints[j].idx_v
            col = data.J[:, iv]
            ax = col[3:] if np.linalg.norm(col[3:]) > 1e-9 else col[:3]
            axes.append(ax / max(np.linalg.norm(ax), 1e-12))
            pos.append(data.oMi[j].translation.copy())
        return pos, axes

    def link_point(self, q, link: str, local) -> np.ndarray:
        """World position at q of a point fixed in the frame of the joint that moves ``link``."""
        pin.forwardKinematics(self.model, self.data, q)
        jid = self.model.frames[self.model.getFrameId(link)].parentJoint
        return self.data.oMi[jid].act(np.asarray(local, dtype=float))

    def draw_contacts(self, target, contacts: dict) -> None:
        """The isolated and the true contact: {"estimate" | "truth": (point, force drawn from where it comes) or
        None}; a point and an arrow of FORCE_M_PER_N each."""
        for who in CONTACT_RGB:
            c = contacts.get(who)
            node = target[f"contact/{who}"]
            if c is None:
                _set_visible(node["point"], False)
                _set_visible(node["arrow"], False)
                continue
            p, f = c
            length = max(FORCE_M_PER_N * float(np.linalg.norm(f)), 1e-4)
            node["point"].set_transform(_translation(p))
            node["arrow"].set_transform(_cylinder_pose(p, p + FORCE_M_PER_N * f))
            _set_scale(node["arrow"], [1.0, length, 1.0])
            _set_visible(node["point"], True)
            _set_visible(node["arrow"], True)

    def draw(self, target, q, q_ghost=None, ropes=(), balls=(), arrows=None, contacts=None):
        """Send one frame to ``target`` (the visualizer, or an animation frame of it).

        Args:
            q: Robot configuration.
            q_ghost: Reference configuration for the ghost.
            ropes: (tie point, anchor, colour rgb, visible) per rope.
            balls: (centre, visible) per ball.
            arrows: τ̂_d per joint where flagged (0 where not).
            contacts: The isolated and true contact (:meth:`draw_contacts`), or ``None``.
        """
        if contacts is not None:
            self.draw_contacts(target, contacts)
        self.viz.viewer = target
        self.viz.display(q)
        if self.ghost is not None and q_ghost is not None:
            self.ghost.viewer = target
            self.ghost.display(q_ghost)
        for k, (a, b, rgb, visible) in enumerate(ropes):
            node = target[f"rope{k}"]
            length = float(np.linalg.norm(b - a)) if visible else 0.0
            node.set_transform(_cylinder_pose(a, b))
            _set_scale(node, [1.0, max(length, 1e-4), 1.0])
            _set_visible(node, bool(visible))
            _set_color(node["<object>"], rgb)
        for k, (c, visible) in enumerate(balls):
            node = target[f"ball{k}"]
            node.set_transform(_translation(c if visible else np.zeros(3)))
            _set_visible(node, bool(visible))
        if arrows is not None:
            pos, axes = self.joint_axes(q)
            for i, tau in enumerate(arrows):
                # Along the joint axis (the sign of τ̂_d), starting clear of the joint's body and at least
                # _arrow_min long, so that it is seen outside the link rather than inside it.
                node = target[f"disturbance/joint{i}"]
                length = max(ARROW_M_PER_NM * abs(float(tau)), self._arrow_min)
                base = pos[i] + axes[i] * self._arrow_gap          # on the axis' positive side, where it is seen
                node.set_transform(_cylinder_pose(base, base + axes[i] * length))
                _set_scale(node, [1.0, length, 1.0])
                _set_visible(node, tau != 0)
                _set_color(node["shaft"]["<object>"], ARROW_POS_RGB if tau > 0 else ARROW_NEG_RGB)   # the sign as the colour


def _translation(p):
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _cylinder_pose(a, b):
    """Pose of a unit-height meshcat cylinder (axis y) centred between a and b, pointing a → b."""
    d = np.asarray(b, float) - np.asarray(a, float)
    n = float(np.linalg.norm(d))
    y = np.array([0.0, 1.0, 0.0])
    R = np.eye(3)
    if n > 1e-9:
        u = d / n
        v = np.cross(y, u)
        s, c = float(np.linalg.norm(v)), float(y @ u)
        if s > 1e-9:
            R = pin.exp3(v / s * np.arctan2(s, c))
        elif c < 0:
            R = np.diag([1.0, -1.0, -1.0])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = (np.asarray(a, float) + np.asarray(b, float)) / 2
    return T


def _is_frame(node) -> bool:
    return type(node).__name__ == "AnimationFrameVisualizer"


def _set_scale(node, s):
    if _is_frame(node):
        node.set_property("scale", "vector3", list(map(float, s)))
    else:
        node.set_property("scale", list(map(float, s)))


def _set_visible(node, visible: bool):
    if _is_frame(node):
        node.set_property("visible", "boolean", bool(visible))
    else:
        node.set_property("visible", bool(visible))


def _set_color(node, rgb):
    if _is_frame(node):
        node.set_property("material.color", "color", [float(x) for x in rgb])
    else:
        node.set_property("color", [float(x) for x in rgb] + [1.0])


# ---------------------------------------------------------------------------- runs


class Replay(NamedTuple):
    """What a replay draws, as arrays over m samples: the motion, and optionally a ghost, the flagged disturbance bars
    and the events (:func:`run_replay` makes one from a simulated run; ``nsmo estimate`` from a recorded log).

    Attributes:
        t: Sample times, s (m,). q: Joint positions (m, n).
        ghost: The reference drawn as a ghost (m, n), or ``None``.
        flags, tau_d_hat: Per sample and joint, the flags and τ̂_d (bars on a flagged joint's axis), or ``None``.
        event_kinds: ``"rope"``, ``"ball"`` or ``"torque"`` per event; event_a, event_b: (m, events, 3) drawing
            points (a rope's tie point and anchor, a ball's centre twice; NaN while hidden); force: (m, events).
        title: The page's title.
        contact_point, contact_force: The simulator's contacts (m, events, 3; NaN while an event does not touch), or
            ``None``.
        isolated: The isolated contacts: (first sample, last sample, link, point in its joint's frame, the force in
            world axes as drawn: from the point outwards, to where it comes from) each, drawn over their flagged
            interval at their peak force.
    """

    t: np.ndarray
    q: np.ndarray
    ghost: np.ndarray | None = None
    flags: np.ndarray | None = None
    tau_d_hat: np.ndarray | None = None
    event_kinds: tuple = ()
    event_a: np.ndarray | None = None
    event_b: np.ndarray | None = None
    force: np.ndarray | None = None
    title: str = "nsmo replay"
    contact_point: np.ndarray | None = None
    contact_force: np.ndarray | None = None
    isolated: tuple = ()


def isolated_contacts(t: np.ndarray, contacts) -> tuple:
    """:attr:`Replay.isolated` from isolated contacts as a run's metrics or ``nsmo estimate``'s summary give them
    (dicts with the interval's ``onset_s``/``end_s`` or ``start_rel``/``end_rel``, ``link``, ``local``, ``force``,
    ``normal``); those that name no point are left out."""
    out = []
    for c in contacts:
        if c is None or c.get("local") is None or c.get("force") is None:
            continue
        a, b = (c["onset_s"], c["end_s"]) if "onset_s" in c else (c["start_rel"], c["end_rel"])
        k0, k1 = int(np.searchsorted(t, a - 1e-9)), int(np.searchsorted(t, b + 1e-9))
        f = np.array(c["force"])
        out.append((k0, k1, c["link"], np.array(c["local"]), f if f @ np.array(c["normal"]) > 0 else -f))
    return tuple(out)


def run_replay(log, metrics: dict | None = None) -> Replay:
    """The :class:`Replay` of a simulated run (a :class:`nsmo.sim.RunLog`): its reference as the ghost, its events,
    and with its ``metrics`` (:func:`nsmo.report.metrics.scenario_metrics`) the contacts isolated beside the true ones."""
    S = log.signals
    tag = "protected" if log.protected else "unprotected"
    isolated = () if metrics is None else isolated_contacts(S["t"], [e.get("contact") for e in
                                                                     metrics["runs"][tag]["events"]])
    return Replay(S["t"], S["q"], S["q_ref"], S["flags"], S["tau_d_hat"], tuple(log.event_kinds), S["event_a"],
                  S["event_b"], S["force"], f"{log.scenario} ({tag})", S["contact_point"], S["contact_force"],
                  isolated)


def _frames(rep: Replay, fps: float):
    t = rep.t
    step = max(1, int(round(1.0 / (fps * (t[1] - t[0]))))) if len(t) > 1 else 1
    return np.arange(0, len(t), step)


def _run_scene(robot, rep: Replay, vis, **kw):
    kinds = list(rep.event_kinds)
    return _Scene(robot, vis, ghost=rep.ghost is not None, n_ropes=kinds.count("rope"), n_balls=kinds.count("ball"),
                  **kw)


def _peak(rep: Replay) -> np.ndarray:
    return rep.force.max(axis=0) if rep.force is not None and rep.force.size else np.zeros(len(rep.event_kinds))


def _frame_args(rep: Replay, k, peak_tension, scene):
    ropes, balls = [], []
    for j, kind in enumerate(rep.event_kinds):
        a, b = rep.event_a[k, j], rep.event_b[k, j]
        visible = bool(np.isfinite(a).all())
        if kind == "rope":
            f = rep.force[k, j] / peak_tension[j] if peak_tension[j] > 0 else 0.0
            rgb = (0.55 + 0.45 * f, 0.55 * (1 - f), 0.55 * (1 - f))
            ropes.append((np.nan_to_num(a), np.nan_to_num(b), rgb, visible))
        elif kind == "ball":
            balls.append((np.nan_to_num(a), visible))
    arrows = None if rep.flags is None else np.where(rep.flags[k], rep.tau_d_hat[k], 0.0)
    return dict(q=rep.q[k], q_ghost=None if rep.ghost is None else rep.ghost[k], ropes=ropes, balls=balls,
                arrows=arrows, contacts=_contacts_at(rep, k, scene))


def _contacts_at(rep: Replay, k: int, scene) -> dict | None:
    """The isolated and the true contact at sample k, each a point and the force drawn towards where it comes from
    (outside the link: against a push, along a pull)."""
    if rep.contact_point is None and not rep.isolated:
        return None
    out = {"estimate": None, "truth": None}
    for k0, k1, link, local, force in rep.isolated:
        if k0 <= k < k1:
            p = scene.link_point(rep.q[k], link, local)
            out["estimate"] = (p, force)
    if rep.contact_point is not None:
        for j, kind in enumerate(rep.event_kinds):
            p, f = rep.contact_point[k, j], rep.contact_force[k, j]
            if np.isfinite(p).all() and np.isfinite(f).all():
                out["truth"] = (p, f if kind == "rope" else -f)
                break
    return out


def _animate(scene, vis, rep: Replay, fps: float, peak) -> None:
    """Record every frame of the run into a meshcat animation on ``vis`` (scrubbable in the viewer)."""
    from meshcat.animation import Animation

    anim = Animation(default_framerate=fps)
    for i, k in enumerate(_frames(rep, fps)):
        with anim.at_frame(vis, i) as fv:
            scene.draw(fv, **_frame_args(rep, k, peak, scene))
    scene.viz.viewer = vis
    if scene.ghost is not None:
        scene.ghost.viewer = vis
    vis.set_animation(anim, play=True, repetitions=1)


def replay_html(robot, rep: Replay, *, fps: float = 40.0, ball_radii=()) -> str:
    """The HTML replay of ``rep`` (see :func:`write_replay_html`); ``ball_radii`` in event order."""
    import meshcat

    rec = SceneRecorder()
    vis = meshcat.Visualizer(window=rec)
    scene = _run_scene(robot, rep, vis, ball_radius=list(ball_radii))
    peak = _peak(rep)
    scene.draw(vis, **_frame_args(rep, 0, peak, scene))
    _animate(scene, vis, rep, fps, peak)
    overlay = (f"{rep.title} — {rep.t[-1]:.1f} s at {fps:g} frames/s\n"
               "ghost: reference; bars on a flagged joint's axis: its disturbance (red > 0, violet < 0)\n"
               "rope colour: tension; magenta: balls; orange: the contact isolated from the estimate, green: the "
               "true one (point and force)\nplay/seek: Open Controls → Animations")
    return rec.html(title=rep.title, overlay=overlay)


def write_replay_html(robot, rep: Replay, path: str | Path, **kw) -> Path:
    """Write the self-contained HTML replay of ``rep`` (a :class:`Replay`; :func:`run_replay` of a run) to ``path``."""
    return atomic_write_text(path, replay_html(robot, rep, **kw))


def live_replay(robot, rep: Replay, *, speed: float = 1.0, fps: float = 40.0, vis=None, ball_radii=(),
                hold: bool = True):
    """Stream ``rep`` to a live meshcat viewer at ``speed`` × real time; returns the visualizer.

    Starts meshcat's local server (its URL is printed) unless ``vis`` is given. After the
    stream the run stays in the viewer as an animation (Open Controls → Animations); with
    ``hold`` and an interactive terminal, the server is kept until Enter is pressed.
    """
    import sys

    import meshcat

    vis = vis or meshcat.Visualizer()
    print(f"meshcat viewer: {vis.url()}", flush=True)
    scene = _run_scene(robot, rep, vis, ball_radius=list(ball_radii))
    peak = _peak(rep)
    start = time.perf_counter()
    for k in _frames(rep, fps):
        delay = rep.t[k] / speed - (time.perf_counter() - start)
        if delay > 0:
            time.sleep(delay)
        scene.draw(vis, **_frame_args(rep, k, peak, scene))
    _animate(scene, vis, rep, fps, peak)
    if hold and sys.stdin is not None and sys.stdin.isatty():
        input("run streamed; press Enter to close the viewer ")
    return vis


def show_configuration(robot, q=None, *, vis=None):
    """Draw one configuration (default q = 0) in a live viewer; returns the meshcat visualizer."""
    import meshcat

    vis = vis or meshcat.Visualizer()
    scene = _Scene(robot, vis, ghost=False)
    scene.draw(vis, q=robot.neutral() if q is None else as_vector(q, robot.n, "q"))
    return vis
