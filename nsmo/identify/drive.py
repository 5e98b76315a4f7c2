r"""Drive gains from a known load: the torque per unit of logged current, per joint, without the vendor's figure.

A log of motor currents gives the joint torque only through the drive gains, :math:`\tau_i = g_i c_i` (motor
constant × gear ratio; :mod:`nsmo.io.log`), which datasheets give within 10 % or not at all. The arm's own dynamics
are unknown too, and the two cannot be told apart from one log: scaling every gain and every parameter together
predicts the same currents. A second log with a **known** load fixes the scale. With the logged torques computed
with the sidecar's nominal gains g⁰ (so :math:`\tilde\tau_i = g^0_i c_i` and :math:`\tau_i = s_i\tilde\tau_i`,
:math:`s_i = g_i/g^0_i`), the base parameters β of the arm (rigid body, rotor inertia, friction, offsets:
:func:`nsmo.identify.regressor.regressor`) and the scales s solve one linear least-squares problem:

.. math::

    \begin{bmatrix} Y_b^{u} & -\mathrm{diag}(\tilde\tau^{u}) & F^{u} \\
                    Y_b^{l} & -\mathrm{diag}(\tilde\tau^{l}) & F^{l} \end{bmatrix}
    \begin{bmatrix}\beta \\ s \\ \mu\end{bmatrix} \approx
    \begin{bmatrix} 0 \\ -Y_{load}^{l}\,\varphi \end{bmatrix}, \qquad s > 0,

unloaded (u) and loaded (l) rows stacked, φ the load's 10 inertial parameters (known), :math:`Y_{load}` the
regressor of the body that carries it mapped to the load's frame, and :math:`F\mu` friction that grows with the
torque a joint carries, :math:`\mu_i |\tilde\tau_i| \tanh(\dot q_i/v_c)` (a load raises a gearbox's friction, and
the fit must not read that as a gain). Solved with the gains bounded positive (``scipy.optimize.lsq_linear``: total
least squares has been seen to give negative gains), the columns scaled to unit norm; standard errors from
:math:`\hat\sigma^2 (A^TA)^{-1}`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from ..errors import IdentificationError, InputError
from .fit import payload_map, stack_samples
from .regressor import base_parameters

__all__ = ["DriveGains", "identify_drive_gains"]

#: The scales s = g/g⁰ the fit may give: a gain more than 5 times off its nominal value is not a gain error.
SCALE_BOUNDS = (0.2, 5.0)


@dataclass
class DriveGains:
    """What :func:`identify_drive_gains` returns.

    Attributes:
        gain, gain_std: The drive gains g (N m per unit of logged current) and their standard errors, per joint.
        nominal: The sidecar's gains g⁰ the logs were converted with.
        scale: g / g⁰.
        load_friction: μ of the load-dependent friction, per joint (fraction of the carried torque).
        rms: The fit's residual RMS per joint, unloaded and loaded (N m).
        condition_number: Of the scaled stacked regressor.
        notes: What was found.
    """

    gain: np.ndarray
    gain_std: np.ndarray
    nominal: np.ndarray
    scale: np.ndarray
    load_friction: np.ndarray
    rms: dict
    condition_number: float
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"drive_gain": self.gain.tolist(), "drive_gain_std": self.gain_std.tolist(),
                "nominal_drive_gain": self.nominal.tolist(), "scale": self.scale.tolist(),
                "load_friction": self.load_friction.tolist(), "rms_Nm": self.rms,
                "condition_number": self.condition_number, "notes": list(self.notes)}


def _load_parameters(load: dict) -> np.ndarray:
    """φ (10) of a load ``{mass, com, inertia}`` (com in its frame, m; inertia about the com, 3 or 3 x 3)."""
    mass = float(load.get("mass", 0.0))
    if not (np.isfinite(mass) and mass > 0):
        raise InputError("load mass", f"expected a positive mass in kg, got {load.get('mass')!r}")
    com = np.asarray(load.get("com", np.zeros(3)), dtype=float).reshape(3)
    inertia = np.asarray(load.get("inertia", np.zeros(3)), dtype=float)
    inertia = np.diag(inertia) if inertia.shape == (3,) else inertia.reshape(3, 3)
    return pin.Inertia(mass, com, inertia).toDynamicParameters()


def _rows(robot, samples, base):
    Y, tau = stack_samples(robot, samples)
    n = robot.n
    v = np.concatenate([s.v.reshape(-1) for s in samples])
    C = np.zeros((len(tau), n))                  # −diag(τ̃): the scale's column per joint
    F = np.zeros((len(tau), n))                  # |τ̃| tanh(q̇/v_c): the load-dependent friction's
    joint = np.tile(np.arange(n), len(tau) // n)
    C[np.arange(len(tau)), joint] = -tau
    F[np.arange(len(tau)), joint] = np.abs(tau) * np.tanh(v / robot.coulomb_velocity[joint])
    return Y, Y[:, base.independent], C, F


def identify_drive_gains(robot, unloaded, loaded, load: dict) -> DriveGains:
    """The drive gains from logs without and with a known load (module docstring).

    Args:
        robot: The nominal :class:`nsmo.Robot`; its ``drive_gain`` are the g⁰ the logs' torques were converted with.
        unloaded, loaded: :class:`~nsmo.identify.data.Samples` of each (an excitation each, the same or not).
        load: ``{frame, mass, com, inertia}`` of the known load (as a sidecar's payload), on ``frame`` (default the
            robot's end effector).

    Raises:
        InputError: No nominal gains, or a bad load.
        IdentificationError: A gain at the bound (the logs do not tell it).
    """
    from scipy.optimize import lsq_linear

    unloaded = list(unloaded) if isinstance(unloaded, (list, tuple)) else [unloaded]
    loaded = list(loaded) if isinstance(loaded, (list, tuple)) else [loaded]
    g0 = robot.drive_gain
    if not np.isfinite(g0).all():
        raise InputError("drive_gain", "the sidecar gives no nominal drive_gain for every joint: the logs' currents "
                                       "need one to be read (set it to the datasheet's value; the fit corrects it)")
    n = robot.n
    phi = _load_parameters(load)
    j, T = payload_map(robot, load.get("frame", robot.end_effector))
    base = base_parameters(robot)
    _, Yb_u, C_u, F_u = _rows(robot, unloaded, base)
    Y_l, Yb_l, C_l, F_l = _rows(robot, loaded, base)
    A = np.vstack([np.hstack([Yb_u, C_u, F_u]), np.hstack([Yb_l, C_l, F_l])])
    b = np.concatenate([np.zeros(Yb_u.shape[0]), -Y_l[:, 10 * (j - 1):10 * j] @ T @ phi])
    norms = np.linalg.norm(A, axis=0)
    norms[norms == 0] = 1.0
    As = A / norms
    nb = Yb_u.shape[1]
    lo = np.full(A.shape[1], -np.inf)
    hi = np.full(A.shape[1], np.inf)
    lo[nb:nb + n], hi[nb:nb + n] = SCALE_BOUNDS[0] * norms[nb:nb + n], SCALE_BOUNDS[1] * norms[nb:nb + n]
    lo[nb + n:] = 0.0                                           # friction grows with the load, never shrinks
    res = lsq_linear(As, b, bounds=(lo, hi), method="bvls")
    x = res.x / norms
    s, mu = x[nb:nb + n], x[nb + n:]
    at_bound = [robot.joint_names[i] for i in range(n) if not SCALE_BOUNDS[0] * 1.001 < s[i] < SCALE_BOUNDS[1] * 0.999]
    if at_bound:
        raise IdentificationError(f"drive gains of {at_bound} at the fit's bound ({SCALE_BOUNDS[0]:g}-"
                                  f"{SCALE_BOUNDS[1]:g} times the nominal): the logs do not tell them (excite those "
                                  "joints, with the load on a link they carry)")
    r = As @ res.x - b
    dof = max(len(b) - A.shape[1], 1)
    cov = float(r @ r) / dof * np.linalg.pinv(As.T @ As)
    std = np.sqrt(np.clip(np.diag(cov), 0, None)) / norms
    m_u = Yb_u.shape[0]
    rms = {"unloaded": np.sqrt((r[:m_u].reshape(-1, n) ** 2).mean(axis=0)).tolist(),
           "loaded": np.sqrt((r[m_u:].reshape(-1, n) ** 2).mean(axis=0)).tolist()}
    notes = [f"known load {phi[0]:g} kg on {load.get('frame', robot.end_effector)}"]
    rel = std[nb:nb + n] / np.maximum(s, 1e-12)
    loose = [f"{robot.joint_names[i]} (±{100 * rel[i]:.1f} %)" for i in range(n) if rel[i] > 0.02]
    if loose:
        notes.append("gains the logs tell poorly: " + ", ".join(loose) + ": the load gives those joints little "
                     "torque (mount it off their axes, e.g. the centre of mass off the last joint's) or the "
                     "excitation moves them little")
    return DriveGains(s * g0, std[nb:nb + n] * g0, g0.copy(), s, mu, rms, float(np.linalg.cond(As)), notes)
