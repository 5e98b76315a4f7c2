r"""The robot model in regressor form, :math:`\tau = Y(q, \dot q, \ddot q)\,\pi`, and its base parameters.

The standard parameters :math:`\pi` are, for every body j of the (reduced) model, its 10
inertial parameters in the frame of its joint, in Pinocchio's order

.. math::

    \pi_j = [m,\; m c_x,\; m c_y,\; m c_z,\; I_{xx},\; I_{xy},\; I_{yy},\; I_{xz},\; I_{yz},\; I_{zz}]

(I about the joint frame's origin; ``pinocchio.computeJointTorqueRegressor`` gives their
columns), then, per joint i, rotor inertia (armature) :math:`I_{a,i}`, viscous
:math:`F_{v,i}` and Coulomb :math:`F_{c,i}` friction in nsmo's smooth form
:math:`F_v\dot q + F_c\tanh(\dot q/v_c)` (eq. 1), and a torque offset :math:`\tau_{0,i}`:

.. math::

    \tau_i = Y_{rb}(q, \dot q, \ddot q)_i\,\pi_{rb} + I_{a,i}\ddot q_i + F_{v,i}\dot q_i
             + F_{c,i}\tanh(\dot q_i/v_c) + \tau_{0,i}.

Not every standard parameter changes the torques: the base parameters (Gautier 1990) are
the combinations that do. :func:`base_parameters` finds them numerically, by QR with
column pivoting of a regressor stacked over random states, and says which standard
parameters each one combines and which no motion can identify.

For identification only, the Coulomb column can follow a stick–slip law instead
(:func:`with_stick_slip`): :math:`F_{c,i}\,\mathrm{sat}((\dot q_i + T_{s,i}\ddot q_i)/v_{c,i})`, a regularized
form of Karnopp's law (D. Karnopp, "Computer simulation of stick-slip friction in mechanical dynamic systems",
ASME J. Dyn. Syst. Meas. Control 107, 1985; not in the paper). Inside the stick band the friction is linear in q̇
and q̈, a stiff damper that brings a reversing joint to rest within about T_s, as sticking holds it; outside it,
±F_c. The acceleration is the forward difference of the logged velocity, the acceleration the torque of that
instant produced: the law is implicit, as stiction is, so it can predict a recorded motion but a causal observer
cannot evaluate it at the same step (the robot model keeps tanh(q̇/v_c)). MuJoCo's ``frictionloss`` with its default ``solref``/``solimp`` is this law with
T_s = 0.0095 s and v_c = F_c/(945 M_eff), M_eff = 1/(M⁻¹)_ii (docs/live.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from ..errors import LogError

__all__ = ["INERTIAL", "BaseParameters", "base_parameters", "parameter_names", "pseudo_inertia", "regressor",
           "standard_parameters", "stack", "stick_slip", "with_coulomb_velocity", "with_stick_slip"]

#: The 10 inertial parameters of a body, in Pinocchio's order.
INERTIAL = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
#: The per-joint parameters after the bodies'.
JOINT = ("armature", "viscous", "coulomb", "offset")


def body_names(robot) -> list[str]:
    """The link each body's parameters belong to (the child link of each actuated joint)."""
    return list(robot.link_names)


def parameter_names(robot) -> list[str]:
    """``"<link>.<parameter>"`` for the bodies, then ``"<joint>.<armature|viscous|coulomb|offset>"``."""
    return ([f"{b}.{p}" for b in body_names(robot) for p in INERTIAL]
            + [f"{j}.{p}" for p in JOINT for j in robot.joint_names])


def standard_parameters(robot) -> np.ndarray:
    """π of the robot's model as loaded (URDF inertias, sidecar armature and friction, zero offsets)."""
    model = robot.model
    rb = np.concatenate([model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)])
    return np.concatenate([rb, robot.armature, robot.viscous, robot.coulomb, np.zeros(robot.n)])


def regressor(robot, q, v, a, data=None) -> np.ndarray:
    """Y (n × (10 n_b + 4 n)) at one state: τ = Y π (rotor inertia, friction and offset included)."""
    model = robot.model
    d = data or robot.data
    Yrb = pin.computeJointTorqueRegressor(model, d, q, v, a)
    n = robot.n
    return np.hstack([Yrb, np.diag(a), np.diag(v), np.diag(np.tanh(v / robot.coulomb_velocity)), np.eye(n)])


def with_coulomb_velocity(Y: np.ndarray, samples, coulomb_velocity) -> np.ndarray:
    """The stacked regressor ``Y`` of ``samples`` (rows k n .. k n + n − 1 for sample k) with each joint's Coulomb
    column at another smoothing velocity, tanh(q̇_i / v_c,i): a copy, the rigid-body columns not computed again."""
    vc = np.asarray(coulomb_velocity, dtype=float)
    v = np.concatenate([s.v.reshape(-1) for s in samples])
    return _with_coulomb_column(Y, np.tanh(v / vc[np.arange(len(v)) % vc.shape[0]]), vc.shape[0])


def _with_coulomb_column(Y: np.ndarray, col: np.ndarray, n: int) -> np.ndarray:
    """A copy of the stacked ``Y`` whose Coulomb columns hold ``col`` (rows,): row r's in joint r mod n's column."""
    rows = np.arange(len(col))
    out = Y.copy()
    out[rows, 12 * n + rows % n] = col                     # the regressor's layout: 10 n, then a, v, Coulomb
    return out


def stick_slip(samples, coulomb_velocity, lead) -> np.ndarray:
    r"""sat((q̇_i + T_{s,i} q̈_i)/v_{c,i}) of every sample, in the stacked rows' layout (rows,): evaluated on the logged
    velocity at the log's rate and its forward difference, then filtered and picked as the samples' torque was
    (the law is nonlinear in the motion: its value at the filtered motion is not the filtered law). ``lead`` T_s and
    ``coulomb_velocity`` v_c per joint (n,).

    Raises:
        LogError: Samples of a log without a velocity column (the law needs the logged velocity, not a difference
            of encoder counts twice over).
    """
    out = []
    for s in samples:
        if s.v_log is None:
            raise LogError(s.source, "the stick-slip friction law needs the log's velocity columns (v.<joint>); "
                                     "this log has none: fit the tanh law (no --stick-lead)")
        dt = 1.0 / s.rate
        acc = np.empty_like(s.v_log)
        acc[:-1] = np.diff(s.v_log, axis=0) / dt
        acc[-1] = acc[-2]
        out.append(s.resample(np.clip((s.v_log + lead * acc) / coulomb_velocity, -1.0, 1.0)).reshape(-1))
    return np.concatenate(out)


def with_stick_slip(Y: np.ndarray, samples, coulomb_velocity, lead) -> np.ndarray:
    """The stacked regressor ``Y`` of ``samples`` with each joint's Coulomb column following the stick–slip law
    (:func:`stick_slip`, module docstring) with lead T_s,i and velocity v_c,i: a copy."""
    vc = np.asarray(coulomb_velocity, dtype=float)
    return _with_coulomb_column(Y, stick_slip(samples, vc, np.asarray(lead, dtype=float)), vc.shape[0])


def stack(robot, q, v, a) -> np.ndarray:
    """The regressors of m states stacked row-wise ((m n) × p): rows of sample k are k n .. k n + n − 1."""
    d = robot.model.createData()
    return np.vstack([regressor(robot, q[k], v[k], a[k], d) for k in range(q.shape[0])])


def pseudo_inertia(p: np.ndarray) -> np.ndarray:
    r"""The 4 × 4 pseudo-inertia :math:`J = [[\tfrac12\mathrm{tr}(I)\,1 - I,\; h], [h^T,\; m]]` of 10 parameters
    (Wensing, Kim, Slotine 2017): the body is physically realizable iff J ⪰ 0 (J ≻ 0 for a non-degenerate one)."""
    m, h = p[0], np.asarray(p[1:4])
    I = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    return np.block([[0.5 * np.trace(I) * np.eye(3) - I, h[:, None]], [h[None, :], np.array([[m]])]])


@dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a robot's regressor: β = P π with P = [I  K] on the pivoted columns.

    Attributes:
        names: The standard parameters' names (p).
        independent: Indices of the standard parameters kept as base parameters (r).
        dependent: Indices of the others that the kept ones absorb.
        K: (r × (p − r)): β_i = π_independent[i] + Σ_j K[i, j] π_dependent[j].
        unidentifiable: Indices of standard parameters no motion changes the torque with.
        rank: r.
        scale: RMS per state of each base parameter's column over the random states (r): the
            excitation a "typical" motion gives it, against which data are judged.
    """

    names: tuple
    independent: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    unidentifiable: tuple
    rank: int
    scale: np.ndarray

    @property
    def P(self) -> np.ndarray:
        """The (r × p) map β = P π."""
        r, p = self.rank, len(self.names)
        P = np.zeros((r, p))
        P[np.arange(r), self.independent] = 1.0
        P[:, self.dependent] = self.K
        return P

    def combinations(self, tol: float = 1e-8) -> list[str]:
        """Each base parameter as text, e.g. ``"link2.mcx + 0.425 link3.m + ..."``."""
        out = []
        for i in range(self.rank):
            terms = [self.names[self.independent[i]]]
            for j, k in enumerate(self.K[i]):
                if abs(k) > tol:
                    terms.append(f"{'+' if k > 0 else '-'} {abs(k):.4g} {self.names[self.dependent[j]]}")
            out.append(" ".join(terms))
        return out


def base_parameters(robot, *, samples: int = 200, tol: float = 1e-7, seed: int = 0) -> BaseParameters:
    """Base parameters by QR with column pivoting of Y stacked over random states.

    States: positions uniform within the limits (±π where none), velocities and
    accelerations normal with unit scale, so every term of eq. (1) is excited. Columns whose
    norm is below ``tol`` times the largest are unidentifiable; the rank is the number of
    diagonal entries of R above ``tol`` · |R₁₁|.
    """
    rng = np.random.default_rng(seed)
    n = robot.n
    q = np.array([robot.random_configuration(rng) for _ in range(samples)])
    v = rng.normal(0.0, 1.0, (samples, n))
    a = rng.normal(0.0, 1.0, (samples, n))
    W = stack(robot, q, v, a)
    norms = np.linalg.norm(W, axis=0)
    _, R, piv = sla.qr(W, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    r = int((diag > tol * diag[0]).sum())
    R1, R2 = R[:r, :r], R[:r, r:]
    K = sla.solve_triangular(R1, R2)
    K[np.abs(K) < 1e-10] = 0.0
    names = tuple(parameter_names(robot))
    zero = tuple(int(j) for j in np.nonzero(norms <= tol * norms.max())[0])
    scale = np.sqrt((W[:, piv[:r]] ** 2).sum(axis=0) / samples)
    return BaseParameters(names, np.asarray(piv[:r]), np.asarray(piv[r:]), K, zero, r, scale)
