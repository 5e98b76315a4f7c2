r"""The surface a contact can touch: candidate points with outward normals on every moving link.

Contact isolation (:mod:`nsmo.detect.isolation`) looks for the point p on the arm's surface and the force F there
whose joint torque :math:`J_p(q)^T F` explains the estimated disturbance. It searches a set of candidate points,
each fixed in its link's joint frame with the surface's outward normal there: :class:`ContactSurface`.

Two sources:

* :meth:`ContactSurface.capsules` — one capsule per link, from the link frame's origin to its child joint's origin
  (:func:`link_segment`, the capsule the simulator's balls and pushes meet), with a radius per link;
* :meth:`ContactSurface.collision` — the URDF's ``<collision>`` geometry through Pinocchio's ``GeometryModel``:
  spheres, capsules, cylinders and boxes sampled on their surface, meshes by their triangles (area-weighted, the
  triangle's normal), all at the same spacing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, UrdfError
from .robot import frame_index
from .urdf import visual_geometry

__all__ = ["ContactSurface", "link_segment"]


def link_segment(robot, frame: str) -> tuple[np.ndarray, np.ndarray]:
    """A link's axis, in the frame's coordinates: from the frame's origin to its child joint's origin (or to the
    farthest other frame on the same joint, e.g. a flange, for the last link; 0.1 m along x when there is none)."""
    model = robot.model
    fid = frame_index(model, frame)
    jid = model.frames[fid].parentJoint
    fMj = model.frames[fid].placement.inverse()
    children = [j for j in range(1, model.njoints) if model.parents[j] == jid]
    if children:
        end = fMj.act(model.jointPlacements[children[0]].translation)
    else:
        on_joint = [f for f in model.frames if f.parentJoint == jid and np.linalg.norm(f.placement.translation) > 1e-6]
        end = fMj.act(on_joint[-1].placement.translation) if on_joint else np.array([0.1, 0.0, 0.0])
    return fMj.act(np.zeros(3)), end


def _basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors orthogonal to the unit ``axis`` and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def capsule_points(a: np.ndarray, b: np.ndarray, radius: float, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (k x 3) and outward normals on the capsule of axis a → b and this radius, about ``spacing`` apart:
    rings along the cylinder and on both hemispherical caps (a sphere when a = b)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    length = float(np.linalg.norm(b - a))
    axis = (b - a) / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])
    e1, e2 = _basis(axis)
    rings = []                    # (centre, normal's axial part, normal's radial part)
    for s in np.linspace(0.0, 1.0, max(2, int(np.ceil(length / spacing)) + 1)) if length > 1e-9 else [0.0]:
        rings.append((a + s * (b - a), 0.0, 1.0))
    n_cap = max(1, int(np.ceil(0.5 * np.pi * radius / spacing)))
    for end, sign in ((a, -1.0), (b, 1.0)):
        for phi in np.arange(1, n_cap + 1) * (0.5 * np.pi / n_cap):
            rings.append((end, sign * np.sin(phi), np.cos(phi)))
    pts, nrm = [], []
    for centre, ax, rad in rings:
        count = max(1, int(np.ceil(2 * np.pi * radius * rad / spacing)))
        th = np.arange(count) * (2 * np.pi / count)
        normal = ax * axis + rad * (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2))
        pts.append(centre + radius * normal)
        nrm.append(normal)
    return np.vstack(pts), np.vstack(nrm)


def _box_points(half: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    pts, nrm = [], []
    for ax in range(3):
        u, w = [i for i in range(3) if i != ax]
        gu = np.linspace(-half[u], half[u], max(2, int(np.ceil(2 * half[u] / spacing)) + 1))
        gw = np.linspace(-half[w], half[w], max(2, int(np.ceil(2 * half[w] / spacing)) + 1))
        U, W = np.meshgrid(gu, gw)
        for sign in (-1.0, 1.0):
            p = np.zeros((U.size, 3))
            p[:, u], p[:, w], p[:, ax] = U.ravel(), W.ravel(), sign * half[ax]
            n = np.zeros_like(p)
            n[:, ax] = sign
            pts.append(p)
            nrm.append(n)
    return np.vstack(pts), np.vstack(nrm)


def _mesh_points(vertices: np.ndarray, triangles: np.ndarray, spacing: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """Area-weighted samples of a triangle mesh (about one per spacing²), each with its triangle's normal."""
    A, B, C = vertices[triangles[:, 0]], vertices[triangles[:, 1]], vertices[triangles[:, 2]]
    cross = np.cross(B - A, C - A)
    area = 0.5 * np.linalg.norm(cross, axis=1)
    keep = area > 1e-12
    A, B, C, cross, area = A[keep], B[keep], C[keep], cross[keep], area[keep]
    count = max(1, int(np.ceil(area.sum() / spacing**2)))
    tri = rng.choice(len(area), size=count, p=area / area.sum())
    r1, r2 = np.sqrt(rng.random(count)), rng.random(count)
    p = (1 - r1)[:, None] * A[tri] + (r1 * (1 - r2))[:, None] * B[tri] + (r1 * r2)[:, None] * C[tri]
    return p, cross[tri] / np.linalg.norm(cross[tri], axis=1, keepdims=True)


def _shape_points(geometry, spacing: float, rng) -> tuple[np.ndarray, np.ndarray] | None:
    """Surface samples of one collision shape in its own frame, or None for a shape nsmo cannot sample."""
    kind = type(geometry).__name__
    if kind == "Sphere":
        return capsule_points(np.zeros(3), np.zeros(3), geometry.radius, spacing)
    if kind in ("Capsule", "Cylinder"):                      # along z, of total axis length 2 halfLength
        h = geometry.halfLength
        if kind == "Capsule":
            return capsule_points(np.array([0, 0, -h]), np.array([0, 0, h]), geometry.radius, spacing)
        p, n = capsule_points(np.array([0, 0, -h]), np.array([0, 0, h]), geometry.radius, spacing)
        return np.column_stack([p[:, :2], np.clip(p[:, 2], -h, h)]), n   # the caps flattened: close enough
    if kind == "Box":
        return _box_points(np.asarray(geometry.halfSide, dtype=float), spacing)
    if kind.startswith("BVHModel"):
        v = np.asarray(geometry.vertices())
        tri = np.array([[t[0], t[1], t[2]] for t in (geometry.tri_indices(i) for i in range(geometry.num_tris))],
                       dtype=int).reshape(-1, 3)
        return _mesh_points(v, tri, spacing, rng) if len(tri) else None
    return None


@dataclass(frozen=True)
class ContactSurface:
    """Candidate contact points, each fixed in the frame of the joint that moves it.

    Attributes:
        joint: (N,) the index (0 … n−1, in :attr:`nsmo.Robot.joint_names` order) of the joint whose link carries
            each point.
        points: (N, 3) the points, in that joint's frame, m.
        normals: (N, 3) the surface's outward unit normal there, in the same frame.
        link_names: The link each joint moves (to name a contact's link).
        spacing: About how far apart neighbouring points are, m.
    """

    joint: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    link_names: tuple
    spacing: float

    def __post_init__(self):
        N = len(self.joint)
        if self.points.shape != (N, 3) or self.normals.shape != (N, 3) or N == 0:
            raise ConfigError("contact surface", "points", self.points.shape, f"({N}, 3) points and normals, N > 0")
        if not (np.isfinite(self.points).all() and np.isfinite(self.normals).all()):
            raise ConfigError("contact surface", "points", "NaN", "finite points and normals")

    def on(self, joint: int) -> np.ndarray:
        """The indices of the points on the link of ``joint``."""
        return np.flatnonzero(self.joint == joint)

    @classmethod
    def capsules(cls, robot, radius=0.05, spacing: float = 0.01) -> "ContactSurface":
        """A capsule per moving link along :func:`link_segment`, of ``radius`` (m: one, or one per joint)."""
        r = np.broadcast_to(np.asarray(radius, dtype=float), (robot.n,)) if np.ndim(radius) == 0 else \
            np.asarray(radius, dtype=float)
        if r.shape != (robot.n,) or not np.isfinite(r).all() or (r <= 0).any():
            raise ConfigError("contact surface", "radius", radius, f"a positive radius, or {robot.n} (one per joint)")
        if not (np.isfinite(spacing) and 1e-3 <= spacing <= 0.2):
            raise ConfigError("contact surface", "spacing", spacing, "a spacing between 0.001 and 0.2 m")
        model = robot.model
        joint, pts, nrm = [], [], []
        for i, link in enumerate(robot.link_names):
            fid = frame_index(model, link)
            a, b = link_segment(robot, link)
            p, n = capsule_points(a, b, float(r[i]), spacing)
            jMf = model.frames[fid].placement               # the link frame in its joint's frame
            pts.append(p @ jMf.rotation.T + jMf.translation)
            nrm.append(n @ jMf.rotation.T)
            joint.append(np.full(len(p), model.joints[model.frames[fid].parentJoint].idx_v))
        return cls(np.concatenate(joint), np.vstack(pts), np.vstack(nrm), tuple(robot.link_names), float(spacing))

    @classmethod
    def collision(cls, robot, spacing: float = 0.01, seed: int = 0) -> "ContactSurface":
        """The URDF's ``<collision>`` geometry, sampled at ``spacing`` (meshes at random, area-weighted, from
        ``seed``). Shapes on the fixed base are left out (no joint moves them)."""
        if robot.urdf is None:
            raise UrdfError(robot.name, "the robot was not loaded from a URDF file: no <collision> geometry")
        model, geom = visual_geometry(robot.urdf, robot.source.parent if robot.source else None, robot.package_dirs,
                                      robot.locked, robot.name, tag="collision")
        rng = np.random.default_rng(seed)
        joint, pts, nrm = [], [], []
        for obj in geom.geometryObjects:
            if obj.parentJoint == 0:
                continue
            sampled = _shape_points(obj.geometry, spacing, rng)
            if sampled is None:
                continue
            p, n = sampled
            M = obj.placement                  # the shape in its joint's frame (meshes are loaded scaled)
            pts.append(p @ M.rotation.T + M.translation)
            nrm.append(n @ M.rotation.T)
            joint.append(np.full(len(p), model.joints[obj.parentJoint].idx_v))
        if not pts:
            raise UrdfError(str(robot.source), "no <collision> geometry on a moving link (use ContactSurface.capsules)")
        return cls(np.concatenate(joint), np.vstack(pts), np.vstack(nrm), tuple(robot.link_names), float(spacing))
