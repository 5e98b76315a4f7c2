r"""Environment models coupled to the robot's motion.

Each element applies a Cartesian force at a point of a named link; the joint
torque is :math:`\tau = J_p(q)^T f`, with :math:`J_p` the point's translational
Jacobian. Elements react to the robot state, so a protective reaction that moves
the arm changes the force it feels:

* :class:`Rope` — tied to a link point and held at an anchor that a person may pull
  back by ``pull`` metres within ``rise`` seconds; pulls only when taut, tension
  :math:`T = k(\ell - \ell_0) + c\,\dot\ell`, clipped at 0.
* :class:`Ball` — a sphere of mass m launched at a link; contact by the Hunt–Crossley
  law :math:`F = k\delta^{3/2}(1 + \alpha\dot\delta)` along the normal, pushing only.
  The link is a capsule (segment + radius) in its frame.
* :class:`Wall` — a stiff wall across a link point's path (clamping: the arm presses into it), spring–damper
  contact :math:`F = \max(k\delta + c\dot\delta, 0)` along its normal, pushing only.
* :class:`Push` — a prescribed force at a point of a link (a person's push: constant, half-sine pulse or ramp), along
  a direction fixed in the link's frame.
* :class:`TorqueEvent` — a prescribed joint-torque profile (constant, half-sine pulse or ramp).
* :class:`PlantFriction` — friction of the *true* plant that the observer's model does not
  contain: Coulomb friction plus static friction after the joint has rested (the
  paper's start-up flag comes from it).

:class:`Environment` gathers the elements; the plant integrates its continuous state
(the balls) together with the robot's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .._checks import per_joint
from .._numba import entry_point
from ..errors import ConfigError, UnknownNameError
from ..model.robot import frame_index
from . import _kernels

__all__ = ["Ball", "Environment", "PlantFriction", "Push", "Rope", "TorqueEvent", "Wall", "contact_link", "contact_point",
           "contact_radius", "shape_scale"]


def _pos(name: str, val: float, source="environment") -> float:
    if not isinstance(val, (int, float)) or isinstance(val, bool) or not np.isfinite(val) or val < 0:
        raise ConfigError(source, name, val, "a finite non-negative number")
    return float(val)


class _Kinematics:
    """Frame placements and Jacobians at a state, computed once per evaluation and shared.

    :meth:`at` makes two Pinocchio calls (the joints' world Jacobians and every frame's placement); a frame's
    rotation and origin are read through views of Pinocchio's data, bound once, and its Jacobian is formed from
    the joints' by a compiled kernel (:func:`nsmo.sim._kernels.frame_jacobian`, the same arithmetic as Pinocchio's
    ``getFrameJacobian``) the first time it is asked for at a state."""

    def __init__(self, robot):
        self.model = robot.model
        self.data = robot.model.createData()
        self.q = np.full(robot.n, np.nan)
        self.n = robot.n
        self._J = self.data.J                 # a view: Pinocchio fills it in place
        self._frames: dict = {}               # fid -> [R view, p view, J6, supporting columns, state stamp]
        self._stamp = 0

    def at(self, q: np.ndarray) -> None:
        if _kernels.take(q, self.q):                      # a new state (kept in self.q)
            pin.computeJointJacobians(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            self._stamp += 1

    def _bind(self, fid: int) -> list:
        joint = self.model.frames[fid].parentJoint
        cols = [c for j in self.model.supports[joint].tolist()[1:]
                for c in range(self.model.joints[j].idx_v, self.model.joints[j].idx_v + self.model.joints[j].nv)]
        oMf = self.data.oMf[fid]
        entry = [oMf.rotation, oMf.translation, np.zeros((6, self.model.nv)), np.array(cols, dtype=np.int64), -1]
        self._frames[fid] = entry
        return entry

    def frame(self, fid: int):
        """(R, p, J6): the frame's rotation, origin and 6 x n Jacobian in world-aligned axes, at the state of the
        last :meth:`at` (views, overwritten by the next state's: copy them to keep them)."""
        entry = self._frames.get(fid) or self._bind(fid)
        if entry[4] != self._stamp:
            _kernels.frame_jacobian(self._J, entry[1], entry[3], entry[2])
            entry[4] = self._stamp
        return entry[0], entry[1], entry[2]

    def point(self, fid: int, offset: np.ndarray, v: np.ndarray):
        """World position, velocity and Jacobian (3 x n) of a point fixed in frame fid."""
        p, pdot, J = np.empty(3), np.empty(3), np.empty((3, self.n))
        _kernels.point_jacobian(*self.frame(fid), np.asarray(offset, dtype=float), v, p, pdot, J)
        return p, pdot, J


@dataclass
class Rope:
    """A rope tied to a link point, held by someone (or something) at an anchor during [start, end].

    Attributes:
        name: Event name.
        frame: Link frame the rope is tied to; ``offset`` is the point in that frame.
        anchor: World anchor point, or ``None`` to place it at start time ``length`` metres
            behind the tie point, against its velocity (the rope is then just taut and the
            arm's motion stretches it).
        length: Rest length ℓ₀, m.
        stiffness, damping: k (N/m) and c (N s/m) of the tension law.
        pull, rise: The anchor moves ``pull`` metres away from the tie point (along the rope
            at start time) over ``rise`` seconds after ``start`` (smoothstep), then stays.
        start, end: When the rope is held, s.
    """

    name: str
    frame: str
    start: float
    end: float
    stiffness: float = 200.0
    damping: float = 2.0
    length: float = 0.3
    anchor: np.ndarray | None = None
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    pull: float = 0.0
    rise: float = 0.05
    kind: str = "rope"

    def bind(self, robot) -> None:
        self.fid = _frame_id(robot, self.frame, self.name)
        for key in ("stiffness", "damping", "length", "start", "end", "pull", "rise"):
            _pos(key, getattr(self, key), self.name)
        if not self.end > self.start:
            raise ConfigError(self.name, "end", self.end, f"a time after start = {self.start}")
        self._anchor = None if self.anchor is None else np.asarray(self.anchor, dtype=float)
        off = np.asarray(self.offset, dtype=float)
        if off.shape != (3,) or not np.isfinite(off).all():
            raise ConfigError(self.name, "offset", self.offset, "a point [x, y, z] in the frame, m")
        self.offset = off
        self._pull_dir = None
        self._tau = np.empty(robot.n)         # the torque of the last evaluation (overwritten by the next)

    @property
    def held(self) -> bool:
        """Whether the rope has been taken up (its pull direction is fixed once it starts)."""
        return self._pull_dir is not None

    def active(self, t: float) -> bool:
        return self.start <= t <= self.end

    def prepare(self, t: float, kin: _Kinematics, q, v) -> None:
        """Fix the anchor at start time when it is given as 'behind'."""
        if self._anchor is None and t >= self.start:
            kin.at(q)
            p, pdot, _ = kin.point(self.fid, self.offset, v)
            speed = np.linalg.norm(pdot)
            direction = pdot / speed if speed > 1e-6 else np.array([1.0, 0.0, 0.0])
            self._anchor = p - self.length * direction
        if self._pull_dir is None and t >= self.start:
            kin.at(q)
            p, _, _ = kin.point(self.fid, self.offset, v)
            d = self._anchor - p
            self._pull_dir = d / max(float(np.linalg.norm(d)), 1e-12)

    def obstacle(self, t: float, kin: _Kinematics, P, obs, J) -> float | None:
        """For Strategy 2's φ_p at kin's state (:meth:`Environment.obstacle_side`): the tie point P, the anchor obs,
        P's Jacobian J and the gap ℓ₀ − |obs − P| (filled in; ``None``, nothing filled, while the rope is not held)."""
        if not (self.start <= t <= self.end and self._pull_dir is not None):
            return None
        return _kernels.rope_side(*kin.frame(self.fid), self.offset, self._anchor, self._pulled(t), self._pull_dir,
                                  self.length, P, obs, J)

    def _pulled(self, t: float) -> float:
        """How far the anchor has moved along its pull direction at t: ``pull`` times the smoothstep over ``rise``."""
        x = (t - self.start) / self.rise if self.rise > 0 else 1.0
        s = 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)
        return self.pull * (3 * s**2 - 2 * s**3)

    def force(self, t, kin, q, v):
        """(joint torque, tension in N); the torque is a buffer the next evaluation overwrites."""
        kin.at(q)
        self._tau.fill(0.0)
        tension = self.accumulate(t, kin, v, self._tau)
        return (self._tau, tension) if tension > 0 else (None, 0.0)

    def accumulate(self, t, kin, v, tau, z=None, zdot=None) -> float:
        """Add the rope's joint torque at t, kin's state (:meth:`_Kinematics.at`) and v into tau; returns the tension
        (0 while it is slack or not held)."""
        if not self.start <= t <= self.end or self._pull_dir is None:
            return 0.0
        R, p, J6 = kin.frame(self.fid)
        return max(_kernels.rope_force(R, p, J6, self.offset, v, self._anchor, self._pulled(t), self._pull_dir,
                                       self.length, self.stiffness, self.damping, tau), 0.0)


@dataclass
class Ball:
    """A ball launched at a link at time ``start`` (Hunt–Crossley contact, no gravity).

    Attributes:
        name: Event name.
        frame: Link frame hit; the link is the capsule from ``segment[0]`` to ``segment[1]``
            (points in the frame) with radius ``link_radius``.
        at: Where along the segment the ball aims (0: first point, 1: second).
        direction: Direction of the ball's velocity in the hit link's frame at launch
            (e.g. [0, 1, 0] hits the link from its −y side), converted to world axes then.
        speed: Ball speed, m/s.
        mass, radius: Ball mass (kg) and radius (m).
        gap: Distance between the ball's surface and the link's at launch, m.
        stiffness: Hunt–Crossley k, N/m^1.5; damping: α, s/m.
        start: Launch time, s.
    """

    name: str
    frame: str
    start: float
    direction: np.ndarray
    segment: tuple
    speed: float = 1.0
    mass: float = 0.5
    radius: float = 0.04
    link_radius: float = 0.02
    at: float = 0.8
    gap: float = 0.005
    stiffness: float = 2000.0
    damping: float = 1.0
    end: float = 0.0  # filled by the simulation: time contact ended
    kind: str = "ball"

    def bind(self, robot) -> None:
        self.fid = _frame_id(robot, self.frame, self.name)
        for key in ("speed", "mass", "radius", "link_radius", "gap", "stiffness", "damping", "start"):
            _pos(key, getattr(self, key), self.name)
        if self.mass <= 0:
            raise ConfigError(self.name, "mass", self.mass, "a positive mass in kg")
        if not 0 <= self.at <= 1:
            raise ConfigError(self.name, "at", self.at, "a fraction in [0, 1] along the link")
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (3,) or not np.isfinite(d).all() or np.linalg.norm(d) == 0:
            raise ConfigError(self.name, "direction", self.direction, "a non-zero 3-vector")
        self._dir = d / np.linalg.norm(d)
        self._a, self._b = (np.asarray(s_, dtype=float) for s_ in self.segment)
        self.launched = False
        self.done = False        # set once the ball has left the link for good (no more evaluation)
        self._tau, self._acc = np.empty(robot.n), np.empty(3)   # the last evaluation's (overwritten by the next)
        self._near, self._point = np.empty(3), np.empty(3)       # prepare's nearest points
        self._touched = False
        self._apart = 0

    def active(self, t: float) -> bool:
        return self.launched and not self.done

    def prepare(self, t, kin, q, v, z=None) -> np.ndarray | None:
        """At launch time, place the ball ``gap`` before the link's aim point; returns its state.

        After the contact, the ball is retired once it has been apart from the link for 50
        control periods while moving away (it then only flies off).
        """
        if self.launched and not self.done and self._touched and z is not None:
            kin.at(q)
            gap = self.nearest(kin, z[:3], self._near, self._point) - self.radius - self.link_radius
            self._apart = self._apart + 1 if gap > 0.01 else 0
            self.done = self._apart >= 50
        if self.launched or t < self.start:
            return None
        kin.at(q)
        aim = self._a + self.at * (self._b - self._a)
        p, _, _ = kin.point(self.fid, aim, v)
        direction = kin.data.oMf[self.fid].rotation @ self._dir
        c = p - direction * (self.radius + self.link_radius + self.gap)
        self.launched = True
        return np.concatenate([c, self.speed * direction])

    def nearest(self, kin: _Kinematics, c, near, point) -> float:
        """At kin's state, the ball at c: near, the link capsule's axis point nearest to it, and point, the capsule's
        surface point towards it (filled in); returns the distance from c to near."""
        R, p, _ = kin.frame(self.fid)
        return _kernels.ball_near(R, p, self._a, self._b, c, self.link_radius, near, point)

    def obstacle(self, t: float, kin: _Kinematics, c, P, obs, J) -> float | None:
        """For Strategy 2's φ_p at kin's state, the ball at c (:meth:`Environment.obstacle_side`): the capsule's axis
        point P nearest to it, obs = c, P's Jacobian J and the gap between the surfaces (``None`` unless it flies)."""
        if not (self.launched and not self.done):
            return None
        return _kernels.ball_side(*kin.frame(self.fid), self._a, self._b, c, self.radius + self.link_radius, P, obs, J)

    def force(self, t, kin, q, v, z):
        """(joint torque, contact force in N, ball acceleration) for ball state z = [c, ċ]; the torque and the
        acceleration are buffers the next evaluation overwrites."""
        kin.at(q)
        self._tau.fill(0.0)
        zdot = np.zeros(6)
        F = self.accumulate(t, kin, v, self._tau, z, zdot)
        self._acc[:] = zdot[3:]
        return (self._tau, F, self._acc) if F > 0 else (None, 0.0, self._acc)

    def accumulate(self, t, kin, v, tau, z=None, zdot=None) -> float:
        """Add the ball's joint torque at kin's state (:meth:`_Kinematics.at`), v and its state z = [c, ċ] into tau,
        and write ż = [ċ, c̈] into zdot; returns the contact force (0 without contact)."""
        R, p, J6 = kin.frame(self.fid)
        F = _kernels.ball_contact(R, p, J6, self._a, self._b, z, v, self.radius + self.link_radius,
                                  self.stiffness, self.damping, self.mass, tau, zdot)
        if F < 0:
            return 0.0
        self._touched = True
        return F


@dataclass
class Wall:
    """A wall across the path of a link point, from ``start`` to ``end`` (clamping: what the arm presses into).

    Attributes:
        name: Event name.
        frame: Link frame of the point that meets the wall; ``offset`` is the point in that frame.
        start, end: When the wall stands, s. At ``start`` it is placed ``gap`` m ahead of the point, across the
            point's velocity then (its outward normal against that velocity), unless ``normal`` and ``plane`` say
            where it is (world axes).
        stiffness, damping: k (N/m) and c (N s/m) of the contact F = max(k δ + c δ̇, 0), δ the point's
            penetration.
    """

    name: str
    frame: str
    start: float
    end: float = np.inf
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gap: float = 0.01
    stiffness: float = 10_000.0
    damping: float = 0.0
    normal: np.ndarray | None = None
    plane: np.ndarray | None = None
    kind: str = "wall"

    def bind(self, robot) -> None:
        self.fid = _frame_id(robot, self.frame, self.name)
        for key in ("stiffness", "damping", "start", "gap"):
            _pos(key, getattr(self, key), self.name)
        if not self.end > self.start:
            raise ConfigError(self.name, "end", self.end, f"a time after start = {self.start}")
        off = np.asarray(self.offset, dtype=float)
        if off.shape != (3,) or not np.isfinite(off).all():
            raise ConfigError(self.name, "offset", self.offset, "a point [x, y, z] in the frame, m")
        self.offset = off
        if (self.normal is None) != (self.plane is None):
            raise ConfigError(self.name, "normal" if self.normal is None else "plane", None,
                              "both 'normal' and 'plane' (a wall given in world axes), or neither (placed ahead)")
        self._plane = self._normal = None
        if self.normal is not None:
            nrm, pl = np.asarray(self.normal, dtype=float), np.asarray(self.plane, dtype=float)
            if nrm.shape != (3,) or not np.isfinite(nrm).all() or np.linalg.norm(nrm) == 0:
                raise ConfigError(self.name, "normal", self.normal, "a non-zero 3-vector (world axes)")
            if pl.shape != (3,) or not np.isfinite(pl).all():
                raise ConfigError(self.name, "plane", self.plane, "a point [x, y, z] of the wall, m (world axes)")
            self._normal, self._plane = nrm / np.linalg.norm(nrm), pl
        self._tau = np.empty(robot.n)         # the torque of the last evaluation (overwritten by the next)

    @property
    def placed(self) -> bool:
        return self._plane is not None

    @property
    def plane_point(self) -> np.ndarray:
        """The wall's point nearest to where it was placed (world axes)."""
        return self._plane

    @property
    def outward_normal(self) -> np.ndarray:
        """The wall's unit normal, pointing out of it towards the arm (world axes)."""
        return self._normal

    def active(self, t: float) -> bool:
        return self.start <= t <= self.end

    def obstacle(self, t: float, kin: _Kinematics, P, obs, J) -> float | None:
        """For Strategy 2's φ_p at kin's state (:meth:`Environment.obstacle_side`): the link point P, the wall's point
        obs across from it, P's Jacobian J and P's distance to the wall (``None`` while it does not stand)."""
        if not (self.start <= t <= self.end and self._plane is not None):
            return None
        return _kernels.wall_side(*kin.frame(self.fid), self.offset, self._plane, self._normal, P, obs, J)

    def prepare(self, t: float, kin: _Kinematics, q, v) -> None:
        """Place the wall ``gap`` ahead of the point at start time (where it is not given)."""
        if self._plane is None and t >= self.start:
            kin.at(q)
            p, pdot, _ = kin.point(self.fid, self.offset, v)
            speed = float(np.linalg.norm(pdot))
            if speed < 1e-6:
                raise ConfigError(self.name, "start", self.start, "a time the point moves (the wall is placed across "
                                                                  "its velocity), or give 'normal' and 'plane'")
            self._normal = -pdot / speed
            self._plane = p - self.gap * self._normal

    def force(self, t, kin, q, v):
        """(joint torque, contact force in N); the torque is a buffer the next evaluation overwrites."""
        kin.at(q)
        self._tau.fill(0.0)
        F = self.accumulate(t, kin, v, self._tau)
        return (self._tau, F) if F > 0 else (None, 0.0)

    def accumulate(self, t, kin, v, tau, z=None, zdot=None) -> float:
        """Add the wall's joint torque at t, kin's state (:meth:`_Kinematics.at`) and v into tau; returns the contact
        force (0 while the point is clear of it)."""
        if not self.start <= t <= self.end or self._plane is None:
            return 0.0
        R, p, J6 = kin.frame(self.fid)
        return max(_kernels.wall_force(R, p, J6, self.offset, v, self._plane, self._normal, self.stiffness,
                                       self.damping, tau), 0.0)


def contact_point(robot, event, q: np.ndarray) -> np.ndarray | None:
    """Where an event meets the arm, in world axes, at each pose of q (m x n): a rope's tie point, a wall's point,
    the point a ball aims at or a push acts at on its link; ``None`` for a joint-torque event."""
    if event.kind == "torque":
        return None
    offset = (event.segment[0] + event.at * (np.asarray(event.segment[1]) - event.segment[0])
              if event.kind in ("ball", "push") else event.offset)
    model, data = robot.model, robot.model.createData()
    fid = _frame_id(robot, event.frame, event.name)
    out = np.empty((len(q), 3))
    for k, qk in enumerate(np.asarray(q, dtype=float)):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = data.oMf[fid].act(np.asarray(offset, dtype=float))
    return out


def contact_link(robot, event) -> int:
    """The index of the joint whose link an event touches (−1 for a joint-torque event)."""
    if event.kind == "torque":
        return -1
    model = robot.model
    return int(model.joints[model.frames[_frame_id(robot, event.frame, event.name)].parentJoint].idx_v)


def contact_radius(events, default: float = 0.05) -> float:
    """The link capsules' radius the events touch (the balls' ``link_radius``, the pushes' ``radius``): the
    simulated arm's surface, which contact isolation searches; ``default`` where no event says."""
    radii = [e.link_radius for e in events if e.kind == "ball"] + [e.radius for e in events
                                                                    if e.kind == "push" and e.radius > 0]
    return float(max(radii)) if radii else default


def shape_scale(shape: str, t: float, start: float, end: float) -> float:
    """A prescribed event's profile at t in [start, end): 1 (``constant``), sin(π s) (half-sine ``pulse``) or s
    (``ramp``), s = (t − start)/(end − start)."""
    s = (t - start) / (end - start)
    return 1.0 if shape == "constant" else float(np.sin(np.pi * s)) if shape == "pulse" else s


@dataclass
class Push:
    r"""A prescribed force on a link point during [start, end): a person's push, of known size and direction.

    The force is :math:`F(t) = f\,\sigma(t)\,R(q)\,d`, with σ the ``shape`` (:func:`shape_scale`), d the unit
    ``direction`` in the link's frame (it turns with the link) and R the frame's rotation; the joint torque is
    :math:`J_p(q)^T F` at the point ``segment[0] + at (segment[1] − segment[0])`` of the frame (the link's axis, as a
    ball aims), or, with a ``radius``, at the point of the capsule of that radius where the push enters it: ``radius``
    back from the axis against d's part across the axis (a push across the link is then along the surface's normal,
    as a hand's is; one with a part along the axis has a tangential part, as a hand's friction gives). Unlike a
    rope, a ball or a wall it does not yield to the arm: the arm's reaction changes where it acts, not how hard.

    Attributes:
        name: Event name.
        frame: Link frame pushed; ``segment`` and ``at`` the point on it (as :class:`Ball`'s).
        force: Peak force f, N.
        direction: In the link's frame.
        shape: ``constant``, ``pulse`` or ``ramp``.
        radius: The link capsule's radius the push acts on, m (0: on the axis).
        across: Keep only d's part across the link's axis (with a radius: a push along the surface's normal).
        start, end: s.
    """

    name: str
    frame: str
    start: float
    end: float
    force: float
    direction: np.ndarray
    segment: tuple
    at: float = 0.8
    shape: str = "pulse"
    radius: float = 0.0
    across: bool = False
    kind: str = "push"

    def bind(self, robot) -> None:
        self.fid = _frame_id(robot, self.frame, self.name)
        for key in ("force", "start", "at", "radius"):
            _pos(key, getattr(self, key), self.name)
        if not self.end > self.start:
            raise ConfigError(self.name, "end", self.end, f"a time after start = {self.start}")
        if not 0 <= self.at <= 1:
            raise ConfigError(self.name, "at", self.at, "a fraction in [0, 1] along the link")
        if self.shape not in ("constant", "pulse", "ramp"):
            raise ConfigError(self.name, "shape", self.shape, "'constant', 'pulse' or 'ramp'")
        d = np.asarray(self.direction, dtype=float)
        if d.shape != (3,) or not np.isfinite(d).all() or np.linalg.norm(d) == 0:
            raise ConfigError(self.name, "direction", self.direction, "a non-zero 3-vector")
        self._dir = d / np.linalg.norm(d)
        a, b = (np.asarray(s_, dtype=float) for s_ in self.segment)
        self._point = a + self.at * (b - a)
        if self.radius > 0 or self.across:
            e = (b - a) / max(float(np.linalg.norm(b - a)), 1e-12)
            across = self._dir - (self._dir @ e) * e
            if np.linalg.norm(across) < 1e-6:
                raise ConfigError(self.name, "direction", self.direction, "a direction with a part across the link's "
                                                                          "axis (with a radius or across, the push "
                                                                          "enters its side)")
            across /= np.linalg.norm(across)
            self._point = self._point - self.radius * across
            if self.across:
                self._dir = across

    @property
    def point(self) -> np.ndarray:
        """Where the push acts, in the frame's coordinates."""
        return self._point

    @property
    def unit_direction(self) -> np.ndarray:
        """d, the push's unit direction in the frame's coordinates."""
        return self._dir

    def active(self, t: float) -> bool:
        return self.start <= t < self.end

    def force_at(self, t, kin, q, v):
        """(joint torque, force in N) at (t, q)."""
        if not self.active(t):
            return None, 0.0
        f = self.force * shape_scale(self.shape, t, self.start, self.end)
        kin.at(q)
        R, _, _ = kin.frame(self.fid)
        _, _, J = kin.point(self.fid, self._point, v)
        return J.T @ (f * (R @ self._dir)), abs(f)


@dataclass
class TorqueEvent:
    """A prescribed joint torque during [start, end]: ``constant``, half-sine ``pulse`` or ``ramp`` (0 → torque)."""

    name: str
    start: float
    end: float
    torque: np.ndarray
    shape: str = "constant"
    kind: str = "torque"

    def bind(self, robot) -> None:
        tq = np.asarray(self.torque, dtype=float)
        if tq.shape != (robot.n,) or not np.isfinite(tq).all():
            raise ConfigError(self.name, "torque", self.torque, f"a list of {robot.n} finite joint torques (N m)")
        if self.shape not in ("constant", "pulse", "ramp"):
            raise ConfigError(self.name, "shape", self.shape, "'constant', 'pulse' or 'ramp'")
        if not self.end > self.start:
            raise ConfigError(self.name, "end", self.end, f"a time after start = {self.start}")
        self._tq = tq

    def active(self, t: float) -> bool:
        return self.start <= t < self.end

    def value(self, t: float) -> np.ndarray | None:
        if not self.active(t):
            return None
        return shape_scale(self.shape, t, self.start, self.end) * self._tq


@dataclass
class PlantFriction:
    r"""Friction of the true plant beyond the robot model's: Coulomb F_c plus static F_s after rest.

    The level is F_s while the joint has stayed below ``stick_velocity`` for at least
    ``stick_time`` (it starts at rest, so the arm starts stuck), F_c otherwise; the
    torque is −(level + load · |u|) · tanh(q̇ / v_eps) − drag · q̇|q̇|: ``load`` is friction that grows
    with the torque the joint transmits (as in harmonic drives), ``drag`` friction that grows with
    the square of the speed; nsmo's model form reproduces neither.

    With ``stick`` (stick–slip, as real drives have it), a joint at rest *holds*: the tanh law alone lets it creep
    under any torque, so after each period's free step the plant applies Karnopp's stick band to the joints together
    (in :meth:`nsmo.sim.Plant.step`): a joint slower than friction could stop within the period sticks where it is,
    and stays stuck while holding it takes no more than F_s + load · |u|; above that it breaks away. While it
    slides the level follows a Stribeck curve, :math:`F_c + (F_s - F_c)\,e^{-(\dot q/v_s)^2}` with v_s =
    ``stribeck_velocity`` (0: F_c), at the period's start. This replaces the time-at-rest level above. (A LuGre
    model would add presliding displacement, micrometres at a joint; it needs a stiff integration at every plant
    step for what a control-period lock gives exactly at rest.)
    """

    coulomb: np.ndarray
    static: np.ndarray
    v_eps: float = 0.02
    stick_velocity: float = 0.01
    stick_time: float = 0.2
    drag: np.ndarray = 0.0
    load: np.ndarray = 0.0
    stick: bool = False
    stribeck_velocity: float = 0.0

    def bind(self, robot) -> None:
        n = robot.n
        for key in ("coulomb", "static", "drag", "load"):
            arr = per_joint(getattr(self, key), n)
            if arr is None or not np.isfinite(arr).all() or np.any(arr < 0):
                raise ConfigError("friction", key, getattr(self, key), f"a non-negative number or {n} of them (N m)")
            setattr(self, key, arr)
        for key in ("v_eps", "stick_velocity", "stick_time"):
            _pos(key, getattr(self, key), "friction")
        if self.v_eps <= 0:
            raise ConfigError("friction", "v_eps", self.v_eps, "a positive velocity (rad/s)")
        # Rows: static, Coulomb, time at rest, current level (starts at rest: stuck).
        self._S = np.vstack([self.static, self.coulomb, np.full(n, float(self.stick_time)),
                             np.maximum(self.static, self.coulomb)])
        self.level = self._S[3]
        self._C = np.array([0.0, self.stick_velocity, self.stick_time])
        self._dt, self._v, self._state_step = 0.0, None, None    # update's last period and velocity vector
        if not isinstance(self.stick, bool):
            raise ConfigError("friction", "stick", self.stick, "true or false")
        _pos("stribeck_velocity", self.stribeck_velocity, "friction")
        #: With ``stick``: where each stuck joint stuck (NaN: sliding), and the torque sticking took last period.
        self.lock = np.full(n, np.nan)
        self.holding = np.zeros(n)
        self._hold = np.maximum(self.static, self.coulomb)
        self._hold_now = np.zeros(n)
        if self.stick:
            self._S[3] = self.coulomb if self.stribeck_velocity <= 0 else self._hold   # starts at rest

    def update(self, dt: float, v: np.ndarray) -> None:
        """The friction state after a period of dt at velocity v (once per control period)."""
        if dt != self._dt:
            self._C[0] = self._dt = dt
        if not self.stick:
            if v is self._v:               # the plant's velocity, the same view every period: no dispatch
                self._state_step(v, self._S, self._C)
            else:
                _kernels.friction_state(v, self._S, self._C)
                self._v, self._state_step = v, entry_point(_kernels.friction_state, v, self._S, self._C)
            return
        if self.stribeck_velocity > 0:
            _kernels.stribeck_level(v, self._S, self.stribeck_velocity)
        else:
            self._S[3] = self.coulomb
        self._S[3][np.isfinite(self.lock)] = 0.0      # a stuck joint's friction is the stick band's, all of it

    def hold_torque(self, u: np.ndarray) -> np.ndarray:
        """With ``stick``: the most a stuck joint holds against, F_s + load · |u| (a view, overwritten next call)."""
        np.abs(u, out=self._hold_now)
        self._hold_now *= self.load
        self._hold_now += self._hold
        return self._hold_now

    def torque(self, v: np.ndarray, u: np.ndarray | None = None) -> np.ndarray:
        """The friction torque at velocity v and transmitted torque u (u = 0 if not given)."""
        level = self.level if u is None else self.level + self.load * np.abs(u)
        return -level * np.tanh(v / self.v_eps) - self.drag * v * np.abs(v)


def _frame_id(robot, frame: str, event: str) -> int:
    if not robot.model.existFrame(frame):
        raise UnknownNameError("frame", f"{frame}' in event '{event}", [f.name for f in robot.model.frames])
    return frame_index(robot.model, frame)


class Environment:
    """All environment elements of a run, evaluated together at each integration stage.

    Args:
        robot: The robot (for kinematics).
        events: Ropes, balls, walls, pushes and torque events.
        friction: Plant friction beyond the model's, or ``None``.
    """

    def __init__(self, robot, events=(), friction: PlantFriction | None = None):
        self.robot = robot
        self.events = list(events)
        self.friction = friction
        for e in self.events:
            e.bind(robot)
        if friction is not None:
            friction.bind(robot)
        self.balls = [e for e in self.events if isinstance(e, Ball)]
        self._ball_index = {id(b): i for i, b in enumerate(self.balls)}
        self.kin = _Kinematics(robot)
        _kernels.warm_up()
        self.z = np.zeros(6 * len(self.balls))
        self._zdot = np.zeros_like(self.z)
        self._zero_tau = np.zeros(robot.n)
        self._zero_tau.flags.writeable = False
        self.forces = np.zeros(len(self.events))
        self._live: list[tuple[int, object]] = []
        self._stages: list[tuple] = []            # the live events as event_torque walks them: (k, e, kind, ball row)
        self._single = None                       # (k, e, ball row) while one rope, wall or ball acts alone
        self.balls_live = False
        # per event, obstacle_side's point on the arm, the obstacle's point and the point's Jacobian
        self._side_buffers = [(np.zeros(3), np.zeros(3), np.zeros((3, robot.n))) for _ in self.events]
        self._tau = np.zeros(robot.n)             # event_torque's buffers
        self._zdot_out = np.zeros_like(self.z)
        self._t = 0.0
        self._idle_until = -np.inf

    def obstacle_side(self, q: np.ndarray) -> np.ndarray | None:
        r"""φ_p per joint for the nearest known obstacle (``None`` if no rope is held and no ball flies).

        The obstacles' positions are what Strategy 2 assumes known: a held rope's anchor, a
        flying ball's centre, a wall's point across from the arm's. The nearest one (rope: stretch beyond its rest
        length; ball: gap to the link's capsule; wall: the point's distance to it) gives

        :math:`\varphi_{p,i} = (p - p_O)\cdot J_i/\|J_i\|`: the robot's point p (tie point of the
        rope, nearest link point to the ball) relative to the obstacle p_O, along the direction p
        moves for q̇_i > 0. This is eq. (33) with the opposite sign: with (33)'s φ_O − q, Table I
        would call a ball a rope (a ball on the positive side of a link can only push it negative);
        with this sign its labels describe the contact (docs/reproduction.md).
        """
        kin, t = self.kin, self._t
        kin.at(q)
        best, best_gap = -1, np.inf
        for k, e in self._live:                           # the obstacles acting now are among the live events
            if isinstance(e, Ball):
                i = 6 * self._ball_index[id(e)]
                gap = e.obstacle(t, kin, self.z[i:i + 3], *self._side_buffers[k])
            elif isinstance(e, (Rope, Wall)):
                gap = e.obstacle(t, kin, *self._side_buffers[k])
            else:
                continue
            if gap is not None and gap < best_gap:
                best_gap, best = gap, k
        if best < 0:
            return None
        out = np.empty(self.robot.n)
        _kernels.obstacle_phi(*self._side_buffers[best], out)
        return out

    def geometry(self, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
        """Fill a, b (m x 3, NaN on entry) with each element's points for drawing: a rope's tie point
        and anchor while it is held, a ball's centre (twice) once launched, a wall's link point and its plane's
        point; left NaN otherwise."""
        if not self._live:
            return  # the arrays are NaN-initialized by the caller
        self.kin.at(q)
        zero = np.zeros(self.robot.n)
        for k, e in self._live:
            if isinstance(e, Rope):
                P, obs, J = self._side_buffers[k]
                if e.obstacle(self._t, self.kin, P, obs, J) is not None:     # held: its tie point and anchor
                    a[k], b[k] = P, obs
            elif isinstance(e, Ball):
                i = 6 * self._ball_index[id(e)]
                a[k] = b[k] = self.z[i:i + 3]
            elif isinstance(e, Wall) and e.placed:
                a[k] = self.kin.point(e.fid, e.offset, zero)[0]
                b[k] = e.plane_point

    def contacts(self, q: np.ndarray, point: np.ndarray, force: np.ndarray) -> None:
        """Fill point and force (m x 3, NaN on entry) with where each element touches the arm and the force it
        exerts there (world axes, N; this period's peak size :attr:`forces` along the direction at q), while it
        does: a rope's tie point and tension, a ball's point on the link's capsule and its push along the normal, a
        wall's point and push, a push's point and force. What contact isolation is judged against."""
        if not self._live:
            return
        self.kin.at(q)
        zero = np.zeros(self.robot.n)
        for k, e in self._live:
            f = self.forces[k]
            if f <= 0 or isinstance(e, TorqueEvent):
                continue
            if isinstance(e, Rope):
                p, obs, J = self._side_buffers[k]
                if e.obstacle(self._t, self.kin, p, obs, J) is None:
                    continue
                d = obs - p
            elif isinstance(e, Ball):
                near, p, _ = self._side_buffers[k]
                i = 6 * self._ball_index[id(e)]
                c = self.z[i:i + 3]
                e.nearest(self.kin, c, near, p)
                d = near - c
            elif isinstance(e, Wall):
                p, d = self.kin.point(e.fid, e.offset, zero)[0], e.outward_normal
            else:
                p = self.kin.point(e.fid, e.point, zero)[0]
                d = self.kin.data.oMf[e.fid].rotation @ e.unit_direction
            point[k] = p
            _kernels.scaled_unit(d, f, force[k])

    def discrete_update(self, t: float, dt: float, q: np.ndarray, v: np.ndarray) -> None:
        """Once per control period: launch balls, fix rope anchors, update the friction state."""
        self._t = t
        if self.friction is not None:
            self.friction.update(dt, v)
        if t < self._idle_until:          # nothing starts, acts or ends before then
            return
        for i, b in enumerate(self.balls):
            z0 = b.prepare(t, self.kin, q, v, self.z[6 * i:6 * i + 6])
            if z0 is not None:
                self.z[6 * i:6 * i + 6] = z0
        for e in self.events:
            if isinstance(e, (Rope, Wall)):
                e.prepare(t, self.kin, q, v)
        # Only the elements that can act during [t, t + dt] are evaluated at the integration stages.
        self._live = [(k, e) for k, e in enumerate(self.events)
                      if (e.active(t) if isinstance(e, Ball) else e.start <= t + dt and t <= e.end)]
        self._stages = [(k, e, "push" if isinstance(e, Push) else "torque" if isinstance(e, TorqueEvent) else "contact",
                         6 * self._ball_index[id(e)] if isinstance(e, Ball) else -1) for k, e in self._live]
        self._zdot_out.fill(0.0)          # a ball not live this period keeps a zero derivative
        #: Whether a ball flies this period (else the balls' state z stands still over it).
        self.balls_live = any(isinstance(e, Ball) for _, e in self._live)
        one = self._stages[0] if len(self._stages) == 1 else None
        self._single = (one[0], one[1], one[3]) if one is not None and one[2] == "contact" else None
        if not self._live:
            self.forces[:] = 0.0          # the plant records forces only while an event is live
            # Idle until the next start (balls in flight keep the environment awake).
            pending = [e.start for e in self.events if e.start > t]
            self._idle_until = (min(pending) - dt) if pending else np.inf

    @property
    def live(self) -> bool:
        """Whether any event may act during the current control period (else only friction does)."""
        return bool(self._live)

    def split(self, z: np.ndarray, h: float) -> int:
        """How many pieces a plant step of h must be cut into so that no flying ball moves more than half its
        contact reach (ball + link radius) per piece: a swept test, so that a fast ball cannot pass through a link
        between two evaluations of the contact (1 when none is that fast)."""
        k = 1
        for b in self.balls:
            if b.launched and not b.done:
                i = 6 * self._ball_index[id(b)]
                speed = float(np.sqrt(z[i + 3] ** 2 + z[i + 4] ** 2 + z[i + 5] ** 2))
                k = max(k, int(np.ceil(speed * h / (0.5 * (b.radius + b.link_radius)))))
        return k

    def evaluate(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray, record: bool = False):
        """Joint torque of every element (friction included) and the balls' state derivative at (t, q, v, z)."""
        tau, zdot = self.event_torque(t, q, v, z, record)
        if self.friction is not None:
            tau = tau + self.friction.torque(v)
        return tau, zdot

    def stage_torque(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """For a plant's integration stage after the period's first: :meth:`event_torque` at (t, q, v, z) added into
        the stage torque ``tau``; returns the balls' state derivative (a buffer). While one rope, wall or ball acts
        alone its kernel adds into tau directly (the same sum: τ + (0 + τ_e) = τ + τ_e)."""
        if self._single is None:
            ev, zdot = self.event_torque(t, q, v, z)
            _kernels.add_into(tau, ev)
            return zdot
        k, e, bi = self._single
        self.kin.at(q)
        f = e.accumulate(t, self.kin, v, tau) if bi < 0 else \
            e.accumulate(t, self.kin, v, tau, z[bi:bi + 6], self._zdot_out[bi:bi + 6])
        if f > self.forces[k]:
            self.forces[k] = f
        return self._zdot_out

    def event_torque(self, t: float, q: np.ndarray, v: np.ndarray, z: np.ndarray, record: bool = False):
        """Joint torque of the events (not the friction) and the balls' state derivative at (t, q, v, z).

        With ``record`` (the first evaluation of a control period), :attr:`forces` restarts at each event's force
        (N, or N m for torque events); later evaluations keep the largest, so :attr:`forces` is the period's peak
        (a contact shorter than a period is not missed).

        The torque and the derivative returned are buffers the next evaluation overwrites (copy them to keep
        them).
        """
        forces = self.forces
        if record:
            forces.fill(0.0)
        if not self._live:
            return self._zero_tau, self._zdot
        tau, zdot, kin = self._tau, self._zdot_out, self.kin
        tau.fill(0.0)
        kin.at(q)
        for k, e, kind, bi in self._stages:
            if kind == "contact":                    # a rope, a wall or a ball: its torque added into tau
                f = e.accumulate(t, kin, v, tau, z[bi:bi + 6], zdot[bi:bi + 6]) if bi >= 0 else \
                    e.accumulate(t, kin, v, tau)
            else:
                f = 0.0
                if kind == "push":
                    tq, f = e.force_at(t, kin, q, v)
                else:
                    tq = e.value(t)
                    if tq is not None:
                        f = float(np.max(np.abs(tq)))
                if tq is not None:
                    tau += tq
            if record or f > forces[k]:
                forces[k] = f
        return tau, zdot
