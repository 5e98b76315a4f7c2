r"""Rigid-body model of a fixed-base manipulator, loaded from URDF into Pinocchio.

The model is the paper's eq. (1),

.. math::

    \tau = M(q)\ddot q + C(q, \dot q)\dot q + G(q) + F(\dot q),

with :math:`M` including rotor inertia (armature) on its diagonal, :math:`C`
in the Christoffel form (so :math:`\dot M - 2C` is skew-symmetric) and

.. math::

    F(\dot q) = F_v \dot q + F_c \tanh(\dot q / v_c),

viscous friction :math:`F_v` (the paper's :math:`c_1, c_2`) plus an optional
smoothed Coulomb term. Everything a URDF cannot hold (armature, friction that
overrides ``<dynamics>``, gravity, the end-effector frame, which joints are
actuated) comes from keyword arguments or from a TOML *sidecar* file next to
the URDF (``arm.urdf`` + ``arm.toml``); keyword arguments win.

Joint conventions: the actuated joints are the URDF's revolute, continuous and
prismatic joints, in Pinocchio's (depth-first) order; ``q`` is the vector of
joint angles/positions (continuous joints are unbounded angles, not cos/sin
pairs), so ``q`` and ``v`` both have length :attr:`Robot.n`.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import pinocchio as pin

from .._checks import as_vector
from ..errors import ConfigError, MissingMeshWarning, UnknownNameError, UrdfError
from .sidecar import (
    payload_inertia,
    per_joint,
    positive,
    read_sidecar,
    unit_sign,
)
from .urdf import LockedJoints, ParsedUrdf, parse_urdf, resolve_mesh_path, visual_geometry

__all__ = ["Robot"]

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


class Robot:
    """A fixed-base manipulator's dynamics (eq. 1), backed by a Pinocchio model.

    Build one with :meth:`from_urdf` or :func:`nsmo.load_robot`. All array
    arguments are length-:attr:`n` vectors in :attr:`joint_names` order and are
    validated (shape, NaN/inf) with an :class:`nsmo.InputError` on failure.

    Attributes:
        name: Robot name.
        model: The (reduced) Pinocchio model; ``model.armature`` holds the rotor inertia.
        data: The Pinocchio data reused by every call (a Robot is not thread-safe).
        n: Number of actuated joints.
        joint_names: Actuated joint names, in order.
        joint_types: ``"revolute"``, ``"continuous"`` or ``"prismatic"`` per joint.
        q_min, q_max: Position limits (``-inf``/``inf`` for continuous joints, and for joints whose
            ``<limit>`` has lower = upper, with a warning).
        v_max: Velocity limits (``inf`` where the URDF gives none).
        tau_max: Effort limits (``inf`` where the URDF gives none).
        viscous: Viscous friction coefficients F_v.
        coulomb: Coulomb friction levels F_c.
        coulomb_velocity: Smoothing velocity v_c of each joint's Coulomb term (n,).
        drive_gain: Joint torque per unit of logged motor current (N m/A), NaN where unknown;
            logs of currents are converted with τ = torque_sign · drive_gain · current.
        torque_sign: +1 or −1 per joint: the sign from a logged torque or current to the URDF axis.
        encoder_counts: Counts per revolution of the joint encoders (the sidecar's ``encoder_counts``), or ``None``
            where unknown (the observer's design then assumes 2¹⁶ unless told).
        payload: The payload added to the model (``{frame, mass, com, inertia}``), or ``None``.
        gravity_vector: Gravity in the world frame (3,).
        end_effector: Name of the end-effector frame.
        source: The URDF path the robot came from (``None`` if built from a model).
        urdf: The URDF as parsed once at load (:class:`~nsmo.model.urdf.ParsedUrdf`: its text, joints and
            meshes), ``None`` if built from a model; :meth:`visual_model` builds the geometry from it.
        package_dirs: Folders where ``package://`` mesh URIs are resolved.
        locked: The joints locked out of the full URDF model (:class:`~nsmo.model.urdf.LockedJoints`), or ``None``.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str | None = None,
        joint_types: Sequence[str] | None = None,
        armature: Any = None,
        viscous: Any = None,
        coulomb: Any = None,
        coulomb_velocity: Any = 0.01,
        drive_gain: Any = None,
        torque_sign: Any = None,
        encoder_counts: float | None = None,
        payload: Mapping | None = None,
        gravity: Sequence[float] | None = None,
        end_effector: str | None = None,
        source: Path | str | None = None,
        urdf: ParsedUrdf | None = None,
        package_dirs: Sequence[Path] = (),
        locked: LockedJoints | None = None,
    ):
        if model.nq != model.nv:
            raise UrdfError(source or model.name, f"model has nq={model.nq} != nv={model.nv}; only 1-DoF joints are supported")
        origin = source if source is not None else "argument"
        self.model = model
        self.n = model.nv
        self.name = name or model.name
        self.source = Path(source) if source is not None else None
        self.joint_names: tuple[str, ...] = tuple(model.names[1:])
        self.joint_types: tuple[str, ...] = tuple(joint_types) if joint_types is not None else tuple(
            "prismatic" if model.joints[i].shortname().startswith("JointModelP") else "revolute"
            for i in range(1, model.njoints)
        )
        if self.n == 0:
            raise UrdfError(origin, "model has no movable joint")
        model.armature[:] = per_joint(armature, self.joint_names, "armature", origin, np.array(model.armature))
        self.viscous = per_joint(viscous, self.joint_names, "viscous", origin, np.array(model.damping))
        self.coulomb = per_joint(coulomb, self.joint_names, "coulomb", origin, np.array(model.friction))
        self._has_coulomb = bool(self.coulomb.any())  # hot-path shortcut; coulomb is fixed after construction
        self.drive_gain = per_joint(drive_gain, self.joint_names, "drive_gain", origin, np.full(self.n, np.nan), positive)
        self.torque_sign = per_joint(torque_sign, self.joint_names, "torque_sign", origin, np.ones(self.n), unit_sign)
        self.encoder_counts = None if encoder_counts is None else positive(encoder_counts, "encoder_counts", origin)
        if self.encoder_counts is not None and self.encoder_counts < 4:
            raise ConfigError(origin, "encoder_counts", encoder_counts, "at least 4 counts per revolution")
        self.coulomb_velocity = per_joint(coulomb_velocity, self.joint_names, "coulomb_velocity", origin,
                                          np.full(self.n, 0.01), positive)
        g = DEFAULT_GRAVITY if gravity is None else gravity
        try:
            g = np.array(g, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise ConfigError(origin, "gravity", gravity, "a list of 3 numbers") from None
        if not np.isfinite(g).all():
            raise ConfigError(origin, "gravity", gravity, "3 finite numbers")
        model.gravity.linear = g
        self.gravity_vector = g
        frames = [f.name for f in model.frames]
        if end_effector is None:             # the last frame on the last joint (a URDF may list frames of the base last)
            distal = [f.name for f in model.frames if f.parentJoint == model.njoints - 1]
            end_effector = distal[-1] if distal else frames[-1]
        elif not model.existFrame(end_effector):
            raise UnknownNameError("frame", end_effector, frames)
        self.end_effector = end_effector
        self.payload = None
        if payload is not None:
            frame, mass, com, inertia = payload_inertia(payload, origin)
            fid = self.frame_id(frame)
            f = model.frames[fid]
            model.inertias[f.parentJoint] += f.placement.act(pin.Inertia(mass, com, inertia))
            self.payload = {"frame": frame, "mass": mass, "com": com.tolist(), "inertia": inertia.tolist()}
        self.q_min = np.array(model.lowerPositionLimit, dtype=float)
        self.q_max = np.array(model.upperPositionLimit, dtype=float)
        cont = [i for i, t in enumerate(self.joint_types) if t == "continuous"]
        self.q_min[cont], self.q_max[cont] = -np.inf, np.inf
        # lower = upper (CAD exporters write lower="0" upper="0" for "not set"): a joint that moves has no
        # position limits then, rather than none of its range (a truly fixed joint is type="fixed").
        same = [i for i in range(self.n) if i not in cont and self.q_min[i] == self.q_max[i]]
        if same:
            import warnings

            warnings.warn(f"{origin}: joints {[self.joint_names[i] for i in same]} have <limit lower = upper>; "
                          "treated as without position limits", stacklevel=2)
            self.q_min[same], self.q_max[same] = -np.inf, np.inf
        self.v_max = np.where(np.array(model.velocityLimit) > 0, model.velocityLimit, np.inf)
        self.tau_max = np.where(np.array(model.effortLimit) > 0, model.effortLimit, np.inf)
        self.data = model.createData()
        self._lower = np.tril_indices(self.n, -1)
        self._check_mass_matrix(origin)
        self.urdf = urdf
        self.package_dirs = tuple(Path(p) for p in package_dirs)
        self.locked = locked
        self._visual = None

    def _check_mass_matrix(self, origin) -> None:
        """Refuse a model whose M(q) is singular (a joint that moves no mass and has no rotor inertia)."""
        rng = np.random.default_rng(0)
        for q in [self.neutral()] + [self.random_configuration(rng) for _ in range(3)]:
            M = pin.crba(self.model, self.data, q)
            M = np.triu(M) + np.triu(M, 1).T
            eig, vec = np.linalg.eigh(M)
            if not np.isfinite(eig).all() or eig[0] <= 1e-10 * max(float(eig[-1]), 1e-300):
                j = int(np.argmax(np.abs(vec[:, 0])))
                raise UrdfError(origin, f"the mass matrix is singular (smallest eigenvalue {eig[0]:.3g}): joint "
                                        f"'{self.joint_names[j]}' moves no mass (does link '{self.link_names[j]}' and "
                                        "what it carries have an <inertial>?); give it one, or an armature")

    def visual_model(self):
        """The Pinocchio model and visual ``GeometryModel`` of the URDF as loaded (locked joints reduced the same
        way, by ``pin.buildReducedModel`` on both), or ``None`` for a robot built from a model. Built from the URDF
        text parsed at load (the file is not read again), once: later calls return the same pair. Meshes that cannot
        be found are left out, with one warning saying how many."""
        if self.urdf is None:
            return None
        if self._visual is None:
            self._visual = visual_geometry(self.urdf, self.source.parent if self.source else None, self.package_dirs,
                                           self.locked, self.name)
        return self._visual

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        joints: Sequence[str] | None = None,
        locked: Mapping[str, float] | None = None,
        armature: Any = None,
        viscous: Any = None,
        coulomb: Any = None,
        coulomb_velocity: Any = None,
        drive_gain: Any = None,
        torque_sign: Any = None,
        encoder_counts: float | None = None,
        payload: Mapping | None = None,
        gravity: Sequence[float] | None = None,
        end_effector: str | None = None,
        name: str | None = None,
        sidecar: bool | str | Path = True,
        package_dirs: Sequence[str | Path] = (),
    ) -> "Robot":
        """Load a manipulator from a URDF file.

        Args:
            path: The URDF file.
            joints: Keep only these joints actuated; the others are locked (see ``locked``).
            locked: Positions of locked joints, ``{name: value}``; default 0 clipped into limits.
            armature, viscous, coulomb: Per-joint parameters: a number for every
                joint, a list in joint order, or a ``{joint: value}`` mapping.
                ``viscous`` and ``coulomb`` default to the URDF's ``<dynamics
                damping/friction>``; ``armature`` to 0.
            coulomb_velocity: Smoothing velocity of the Coulomb term (rad/s): one number, or one per joint.
            drive_gain, torque_sign: Per joint, for logs of motor currents: τ = torque_sign ·
                drive_gain · current (drive_gain in N m/A: motor constant × gear ratio; sign ±1).
            encoder_counts: Counts per revolution of the joint encoders (for the observer's design).
            payload: A load rigidly attached to a frame, ``{frame, mass, com, inertia}`` (com in
                the frame, inertia about the com in the frame's axes); added to the body of the
                frame's joint (what ``nsmo identify --payload`` finds).
            gravity: Gravity vector in the world frame; default ``(0, 0, -9.81)``.
            end_effector: Frame used as end effector; default the chain's last frame.
            name: Robot name; default the URDF's ``<robot name>``.
            sidecar: ``True`` reads ``<path stem>.toml`` beside the URDF if it exists,
                ``False`` ignores it, a path reads that file (which must exist).
                Keyword arguments override sidecar values.
            package_dirs: Folders where ``package://`` mesh URIs are resolved.

        Raises:
            UrdfError: Missing file, malformed XML, no movable joint, floating base.
            ConfigError: Bad sidecar key or value (unknown key, negative inertia/friction).
            UnknownNameError: Unknown joint or frame name.
        """
        path = Path(path)
        parsed = parse_urdf(path)
        given = dict(joints=joints, locked=locked, armature=armature, viscous=viscous, coulomb=coulomb,
                     coulomb_velocity=coulomb_velocity, drive_gain=drive_gain, torque_sign=torque_sign,
                     encoder_counts=encoder_counts, payload=payload, gravity=gravity, end_effector=end_effector, name=name)
        params, sources, side_src = _merge_sidecar(path, sidecar, given)
        pkg_dirs = [Path(p) for p in package_dirs]
        _warn_missing_meshes(path, parsed, pkg_dirs)
        model, locked_info = _reduced_model(path, parsed, params, sources, side_src)
        try:
            return cls(model, name=params.get("name") or parsed.robot_name,
                       joint_types=[parsed.joints[nm].type if nm in parsed.joints else "revolute"
                                    for nm in model.names[1:]],
                       armature=params.get("armature"), viscous=params.get("viscous"), coulomb=params.get("coulomb"),
                       coulomb_velocity=params.get("coulomb_velocity", 0.01), drive_gain=params.get("drive_gain"),
                       torque_sign=params.get("torque_sign"), encoder_counts=params.get("encoder_counts"),
                       payload=params.get("payload"),
                       gravity=params.get("gravity"), end_effector=params.get("end_effector"), source=path,
                       urdf=parsed, package_dirs=pkg_dirs, locked=locked_info)
        except ConfigError as exc:
            # Name where the bad value came from: the sidecar file or a keyword argument.
            key = exc.key.split(".")[0].split("[")[0]
            raise ConfigError(sources.get(key, "argument"), exc.key, exc.value, exc.expected) from None
        except UnknownNameError as exc:
            if exc.kind == "frame" and exc.name == params.get("end_effector"):
                raise UnknownNameError("frame", f"{exc.name}' in '{sources.get('end_effector', 'argument')}' key "
                                       "'end_effector", exc.known) from None
            raise

    # ------------------------------------------------------------------ validation helpers
    def _q(self, q, name="q") -> np.ndarray:
        return as_vector(q, self.n, name)

    def frame_id(self, frame: str) -> int:
        """Pinocchio index of a frame, or :class:`UnknownNameError` listing the frames."""
        if not isinstance(frame, str) or not self.model.existFrame(frame):
            raise UnknownNameError("frame", str(frame), [f.name for f in self.model.frames])
        return frame_index(self.model, frame)

    @property
    def units(self) -> tuple[dict, ...]:
        """Per joint, the units of its position, velocity and effort: rad, rad/s, N m (revolute and continuous)
        or m, m/s, N (prismatic)."""
        rev, pri = {"q": "rad", "v": "rad/s", "tau": "N m"}, {"q": "m", "v": "m/s", "tau": "N"}
        return tuple(pri if t == "prismatic" else rev for t in self.joint_types)

    @property
    def armature(self) -> np.ndarray:
        """Rotor inertia added to the diagonal of M (copy)."""
        return np.array(self.model.armature)

    @property
    def link_names(self) -> tuple[str, ...]:
        """The link (body frame) moved by each actuated joint, in joint order."""
        out = []
        for jid in range(1, self.model.njoints):
            bodies = [f.name for f in self.model.frames if f.parentJoint == jid and f.type == pin.FrameType.BODY]
            out.append(bodies[0] if bodies else self.model.names[jid])
        return tuple(out)

    @property
    def gravity_loaded(self) -> bool:
        """Whether gravity loads any joint (G(q) ≠ 0 somewhere); False for the paper's horizontal arm."""
        if not hasattr(self, "_gravity_loaded"):
            rng = np.random.default_rng(0)
            qs = [self.neutral()] + [self.random_configuration(rng) for _ in range(8)]
            self._gravity_loaded = any(np.abs(self.gravity(q)).max() > 1e-9 for q in qs)
        return self._gravity_loaded

    def neutral(self) -> np.ndarray:
        """Zero configuration, clipped into the position limits."""
        return np.clip(np.zeros(self.n), self.q_min, self.q_max)

    def random_configuration(self, rng: np.random.Generator, margin: float = 0.0) -> np.ndarray:
        """A uniformly random configuration inside the limits (continuous joints in [-pi, pi])."""
        lo = np.where(np.isfinite(self.q_min), self.q_min, -np.pi) + margin
        hi = np.where(np.isfinite(self.q_max), self.q_max, np.pi) - margin
        return rng.uniform(lo, hi)

    # ------------------------------------------------------------------ dynamics (eq. 1)
    def mass_matrix(self, q, data=None) -> np.ndarray:
        """Joint-space inertia M(q) of eq. (1), rotor inertia included (symmetric, n x n), computed in ``data``
        (a Pinocchio ``Data`` of :attr:`model`: a loop with its own shares nothing; default the robot's)."""
        return self._mass_matrix(self._q(q), data)

    def _mass_matrix(self, q: np.ndarray, data=None) -> np.ndarray:
        M = pin.crba(self.model, self.data if data is None else data, q).copy()
        M[self._lower] = M.T[self._lower]   # CRBA fills the upper triangle
        return M

    def coriolis_matrix(self, q, v) -> np.ndarray:
        """C(q, q̇) of eq. (1) in the Christoffel form, so Ṁ − 2C is skew-symmetric."""
        return pin.computeCoriolisMatrix(self.model, self.data, self._q(q), self._q(v, "v")).copy()

    def gravity(self, q) -> np.ndarray:
        """Gravity torque G(q) of eq. (1)."""
        return pin.computeGeneralizedGravity(self.model, self.data, self._q(q)).copy()

    def friction(self, v) -> np.ndarray:
        """Friction torque F(q̇) = F_v q̇ + F_c tanh(q̇ / v_c)."""
        return self.friction_torque(self._q(v, "v"))

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """:meth:`friction` unchecked, for loops that pass float vectors of the robot's size."""
        if self._has_coulomb:
            return self.viscous * v + self.coulomb * np.tanh(v / self.coulomb_velocity)
        return self.viscous * v

    def nonlinear_effects(self, q, v) -> np.ndarray:
        """h(q, q̇) = C(q, q̇)q̇ + G(q) + F(q̇), the non-inertial part of eq. (1)."""
        q, v = self._q(q), self._q(v, "v")
        return pin.nonLinearEffects(self.model, self.data, q, v) + self.friction_torque(v)

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """q̈ solving M q̈ + C q̇ + G + F = tau (eq. 1), by Pinocchio's ABA."""
        q, v, tau = self._q(q), self._q(v, "v"), self._q(tau, "tau")
        return pin.aba(self.model, self.data, q, v, tau - self.friction_torque(v)).copy()

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """tau = M q̈ + C q̇ + G + F (eq. 1), by Pinocchio's RNEA."""
        q, v, a = self._q(q), self._q(v, "v"), self._q(a, "a")
        return pin.rnea(self.model, self.data, q, v, a) + self.friction_torque(v)

    def kinetic_energy(self, q, v) -> float:
        """½ q̇ᵀ M(q) q̇ (rotor inertia included)."""
        v = self._q(v, "v")
        return 0.5 * float(v @ self.mass_matrix(q) @ v)

    def potential_energy(self, q) -> float:
        """Gravitational potential energy of the links."""
        return float(pin.computePotentialEnergy(self.model, self.data, self._q(q)))

    # ------------------------------------------------------------------ kinematics
    def _offset(self, offset) -> np.ndarray:
        return np.zeros(3) if offset is None else as_vector(offset, 3, "offset")

    def frame_position(self, q, frame: str | None = None, offset=None) -> np.ndarray:
        """World position of a point fixed in ``frame`` (default the end effector).

        Args:
            q: Joint positions.
            frame: Frame name; default :attr:`end_effector`.
            offset: The point in the frame's coordinates (default its origin).
        """
        fid = self.frame_id(frame or self.end_effector)
        q = self._q(q)
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf[fid]
        return oMf.translation + oMf.rotation @ self._offset(offset)

    def frame_jacobian(self, q, frame: str | None = None, offset=None) -> np.ndarray:
        r"""Translational Jacobian J (3 x n) of a point fixed in ``frame``, in world axes.

        The point's world velocity is :math:`\dot p = J(q)\dot q`, so a Cartesian
        force f applied there acts on the joints as :math:`\tau = J^T f`.
        """
        fid = self.frame_id(frame or self.end_effector)
        q = self._q(q)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J6 = pin.getFrameJacobian(self.model, self.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        r = self.data.oMf[fid].rotation @ self._offset(offset)
        # v_p = v_o + ω × r  =>  J_p = J_lin − [r]× J_ang
        return J6[:3] - _skew(r) @ J6[3:]

    def modified(self, *, inertias: Sequence | None = None, armature=None, viscous=None, coulomb=None,
                 coulomb_velocity=None, payload: Mapping | None = None, name: str | None = None,
                 gravity=None) -> "Robot":
        """A new Robot on a copy of this one's model, with other dynamic parameters (kinematics, limits unchanged).

        Args:
            inertias: One ``pinocchio.Inertia`` per body (joint order), or ``None`` to keep them.
            armature, viscous, coulomb, coulomb_velocity: Per-joint values as for :meth:`from_urdf` (default: this
                robot's).
            payload: A payload table added on top (see :meth:`from_urdf`).
            name: The new robot's name (default: this one's).
            gravity: The gravity vector (default: this one's); ``[0, 0, 0]`` is the model an arm that compensates its
                own weight presents to the torque it is sent (a Franka arm in torque control).
        """
        model = self.model.copy()
        if inertias is not None:
            if len(inertias) != self.n:
                raise ConfigError("argument", "inertias", len(inertias), f"{self.n} inertias, one per body")
            for j, inertia in enumerate(inertias, start=1):
                model.inertias[j] = inertia
        model.armature[:] = self.armature
        robot = Robot(model, name=name or self.name, joint_types=self.joint_types,
                      armature=self.armature if armature is None else armature,
                      viscous=self.viscous if viscous is None else viscous,
                      coulomb=self.coulomb if coulomb is None else coulomb,
                      coulomb_velocity=self.coulomb_velocity if coulomb_velocity is None else coulomb_velocity,
                      drive_gain=self.drive_gain if np.isfinite(self.drive_gain).all() else None,
                      torque_sign=self.torque_sign, encoder_counts=self.encoder_counts, payload=payload,
                      gravity=self.gravity_vector if gravity is None else gravity,
                      end_effector=self.end_effector, source=self.source, urdf=self.urdf,
                      package_dirs=self.package_dirs, locked=self.locked)
        if payload is None:
            robot.payload = self.payload
        return robot

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, n={self.n}, joints={list(self.joint_names)})"


#: URDFs whose missing meshes were already reported (the warning is given once per file and process).
_WARNED_MESHES: set[str] = set()


def frame_index(model, name: str) -> int:
    """Pinocchio's index of the frame ``name``; where a link and a joint share the name (URDFs often do), the link's
    (Pinocchio's own ``getFrameId`` refuses the ambiguity)."""
    ids = [i for i, f in enumerate(model.frames) if f.name == name]
    body = [i for i in ids if model.frames[i].type == pin.FrameType.BODY]
    return (body or ids)[0]


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


# ---------------------------------------------------------------------------- the steps of Robot.from_urdf


def _merge_sidecar(path: Path, sidecar, given: dict) -> tuple[dict, dict, Any]:
    """The sidecar's keys (``<stem>.toml`` beside the URDF, or the file ``sidecar`` names) overridden by the keyword
    arguments that were given; and where each value came from (the file, or ``"argument"``)."""
    side: dict[str, Any] = {}
    side_src: Any = "argument"
    if sidecar is True:
        candidate = path.with_suffix(".toml")
        if candidate.is_file():
            side, side_src = read_sidecar(candidate), candidate
    elif sidecar:
        side, side_src = read_sidecar(Path(sidecar)), Path(sidecar)
    params = dict(side)
    sources = {k: side_src for k in side}
    for key, val in given.items():
        if val is not None:
            params[key], sources[key] = val, "argument"
    return params, sources, side_src


def _warn_missing_meshes(path: Path, parsed: ParsedUrdf, pkg_dirs) -> None:
    """One warning per URDF file (not at every load, nor again when it is loaded by another path to it) when some of
    its meshes cannot be found."""
    missing = [m for m in parsed.meshes if resolve_mesh_path(m, path.parent, pkg_dirs) is None]
    key = str(path.resolve())
    if missing and key not in _WARNED_MESHES:
        _WARNED_MESHES.add(key)
        warnings.warn(f"{path}: {len(missing)} mesh file(s) not found (dynamics are unaffected; visualization will "
                      f"draw primitives), e.g. {missing[0]}", MissingMeshWarning, stacklevel=3)


def _check_joint_choice(params: dict, sources: dict, movable: list) -> tuple[Any, Mapping]:
    """The ``joints`` kept and the ``locked`` positions, every name and value checked."""
    keep = params.get("joints")
    lock_pos = params.get("locked") or {}
    if keep is not None:
        if not isinstance(keep, (list, tuple)) or not all(isinstance(k, str) for k in keep) or not keep:
            raise ConfigError(sources.get("joints"), "joints", keep, "a non-empty list of joint names")
        for k in keep:
            if k not in movable:
                raise UnknownNameError("joint", f"{k}' in '{sources.get('joints')}' key 'joints", movable)
    if not isinstance(lock_pos, Mapping):
        raise ConfigError(sources.get("locked"), "locked", lock_pos, "a {joint = position} table")
    for k, val in lock_pos.items():
        if k not in movable:
            raise UnknownNameError("joint", f"{k}' in '{sources.get('locked')}' key 'locked", movable)
        if keep is not None and k in keep:
            raise ConfigError(sources.get("locked"), f"locked.{k}", val, "a joint that is not also in 'joints'")
        if isinstance(val, bool) or not isinstance(val, (int, float)) or not math.isfinite(val):
            raise ConfigError(sources.get("locked"), f"locked.{k}", val, "a finite number")
    return keep, lock_pos


def _reduced_model(path: Path, parsed: ParsedUrdf, params: dict, sources: dict, side_src):
    """Pinocchio's model of the URDF with the joints that are not kept locked (``pin.buildReducedModel``), its
    ``<dynamics>`` damping and friction (Pinocchio's copies do not survive the reduction), and the lock information."""
    try:
        full = pin.buildModelFromXML(parsed.xml)
    except Exception as exc:  # Pinocchio raises RuntimeError/ValueError with its own text
        raise UrdfError(path, f"Pinocchio cannot build a model: {exc}") from None
    if full.nq != full.nv:
        raise UrdfError(path, "contains joints with more than one degree of freedom")
    movable = list(full.names[1:])
    keep, lock_pos = _check_joint_choice(params, sources, movable)
    to_lock = [nm for nm in movable if (keep is not None and nm not in keep) or nm in lock_pos]
    locked_info, model = None, full
    if to_lock:
        q_ref = pin.neutral(full)
        for nm in to_lock:
            iq = full.joints[full.getJointId(nm)].idx_q
            lo, hi = full.lowerPositionLimit[iq], full.upperPositionLimit[iq]
            q_ref[iq] = float(np.clip(lock_pos.get(nm, 0.0), lo, hi)) if lo <= hi else lock_pos.get(nm, 0.0)
        ids = tuple(full.getJointId(nm) for nm in to_lock)
        if len(ids) == len(movable):
            raise ConfigError(sources.get("joints", side_src), "joints", keep, "at least one joint left actuated")
        model = pin.buildReducedModel(full, list(ids), q_ref)
        locked_info = LockedJoints(ids, q_ref)
    names = list(model.names[1:])
    kept_mimic = [nm for nm in names if nm in (parsed.mimic or {})]
    if kept_mimic:
        raise UrdfError(path, f"joint(s) {kept_mimic} follow another joint (<mimic> of "
                              f"{[parsed.mimic[nm] for nm in kept_mimic]}); nsmo models independent joints: keep "
                              "them out of the actuated ones (sidecar 'joints' = the others; they are locked)")
    model.damping[:] = [parsed.joints[nm].damping if nm in parsed.joints else 0.0 for nm in names]
    model.friction[:] = [parsed.joints[nm].friction if nm in parsed.joints else 0.0 for nm in names]
    return model, locked_info
