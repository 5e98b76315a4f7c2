r"""Least-squares identification of the base parameters, and its physically consistent form.

With the samples' regressors stacked, :math:`\tau = Y\pi` (:mod:`nsmo.identify.regressor`),
the torques only see the base parameters :math:`\beta = P\pi`, :math:`Y\pi = Y_b\beta`:

* ``"ols"`` — :math:`\hat\beta = \arg\min\|Y_b\beta - \tau\|^2`, standard errors from
  :math:`\hat\sigma^2 (Y_b^TY_b)^{-1}` (Gautier's base-parameter least squares);
* ``"wls"`` — the same with each joint's rows weighted by 1/σ̂ᵢ, σ̂ᵢ its OLS residual's
  standard deviation;
* ``"consistent"`` — a semidefinite program over the standard parameters (Wensing, Kim,
  Slotine, "Linear Matrix Inequalities for Physically Consistent Inertial Parameter
  Identification", IEEE RA-L 2017): the WLS cost, each body's pseudo-inertia
  :math:`J(\pi_j) \succeq 0` and its mass > 0, armature, viscous and Coulomb friction ≥ 0,
  plus a small pull :math:`\lambda\|C(\pi - \pi_{URDF})\|^2` towards the URDF's values
  (C: each parameter's column norm, floored), so that what the data cannot see stays at the
  CAD values. Solved with cvxpy (Clarabel), on the R factor of the stacked regressor.

:func:`identify` fits the whole arm; with ``payload=FRAME`` only a load attached to that
frame (its 10 parameters in the frame), the arm known. The Coulomb term's smoothing velocity
:math:`v_{c,i}` of :math:`F_{c,i}\tanh(\dot q_i/v_{c,i})` is the model's unless asked to be
chosen from the data (``coulomb_velocity="auto"``, :func:`fit_coulomb_velocity`; not in the paper).
With ``stick_lead`` the Coulomb level is fitted with the stick–slip law
:math:`F_{c,i}\,\mathrm{sat}((\dot q_i + T_{s,i}\ddot q_i)/v_{c,i})` instead (Karnopp 1985;
:mod:`nsmo.identify.regressor`), its lead and velocity given or chosen from the data
(:func:`fit_stick_slip`); the identified robot model keeps :math:`F_{c,i}\tanh(\dot q_i/v_{c,i})`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import scipy.linalg as sla

from .._checks import per_joint, positive_scalar
from ..errors import IdentificationError, InputError, NsmoError
from .regressor import (
    INERTIAL,
    BaseParameters,
    base_parameters,
    parameter_names,
    pseudo_inertia,
    regressor,
    standard_parameters,
    with_coulomb_velocity,
    with_stick_slip,
)

__all__ = ["COULOMB_VELOCITIES", "METHODS", "STICK_LEADS", "STICK_VELOCITIES", "Identification", "fit_coulomb_velocity",
           "fit_stick_slip", "identify", "identify_arm", "identify_payload", "stack_samples"]

METHODS = ("ols", "wls", "consistent")
#: The smoothing velocities, rad/s, that :func:`fit_coulomb_velocity` tries for each joint.
COULOMB_VELOCITIES = (0.001, 0.002, 0.003, 0.005, 0.01, 0.02, 0.05)
#: The stick–slip law's leads T_s, s, that :func:`fit_stick_slip` tries for each joint (0: a saturated linear law).
STICK_LEADS = (0.0, 0.0025, 0.005, 0.0075, 0.01, 0.015, 0.02)
#: Its velocities v_c, rad/s: 1 mrad/s to 44 mrad/s in steps of 1.25 (the law's fit is sharper in v_c than tanh's:
#: on the franka-sim FR3, joint 7 leaves 0.05 of the guessed model's error at 7.5 mrad/s, 0.25 at 4 or 12).
STICK_VELOCITIES = tuple(round(0.001 * 1.25 ** k, 7) for k in range(18))
_MIN_MASS = 1e-6


@dataclass
class Identification:
    """The result of :func:`identify`.

    Attributes:
        method: ``"ols"``, ``"wls"`` or ``"consistent"``.
        names: Names of the parameters ``pi`` (standard parameters, or the payload's 10).
        pi: The identified parameters (for ``"ols"``/``"wls"`` on the whole arm: the URDF's
            values changed as little as possible to give the identified base parameters).
        pi_nominal: The same parameters of the model before identification.
        base: The base parameters (``None`` in payload mode, where all 10 are identified).
        beta, beta_std: The base parameters' estimate and standard errors (OLS/WLS).
        condition_number: Of the stacked base regressor with unit-norm columns.
        rms_nominal, rms_identified: Torque prediction RMS per joint on the identification data.
        robot: The identified :class:`nsmo.Robot` (``None`` if the parameters are not physical).
        payload: In payload mode: ``{frame, mass, com, inertia}`` (com in the frame, inertia
            about the com); ``None`` otherwise.
        pseudo_inertia_min_eig: Smallest eigenvalue of each body's pseudo-inertia (≥ 0: physical).
        notes: Warnings and what was done.
        load_friction: With ``load_friction``: μ per joint (:func:`identify_arm`), or in payload mode μ per joint,
            then the Coulomb change per joint (:func:`identify_payload`); ``None`` otherwise.
        stribeck, stribeck_velocity: With a Stribeck velocity v_s: the static friction above Coulomb's, ΔF_s per
            joint (N m), and v_s; ``None`` otherwise.
        beta_names: The names of ``beta`` (the base parameters fitted, then the load-dependent and Stribeck terms).
        coulomb_velocity: Each joint's v_c the fit used (the nominal model's unless chosen; the identified robot's).
        stick_lead: With the stick–slip law: each joint's lead T_s, s (the law in the prediction, not in the robot
            model); ``None`` otherwise.
    """

    method: str
    names: tuple
    pi: np.ndarray
    pi_nominal: np.ndarray
    base: BaseParameters | None
    beta: np.ndarray
    beta_std: np.ndarray
    condition_number: float
    rms_nominal: np.ndarray
    rms_identified: np.ndarray
    robot: object
    payload: dict | None
    pseudo_inertia_min_eig: list
    notes: list = field(default_factory=list)
    load_friction: np.ndarray | None = None
    stribeck: np.ndarray | None = None
    stribeck_velocity: float | None = None
    beta_names: tuple | None = None
    coulomb_velocity: np.ndarray | None = None
    stick_lead: np.ndarray | None = None


def stack_samples(robot, samples) -> tuple[np.ndarray, np.ndarray]:
    """The regressor Y and the torques τ of every sample, stacked (rows k n .. k n + n − 1 for sample k)."""
    d = robot.model.createData()
    Y = np.vstack([regressor(robot, s.q[k], s.v[k], s.a[k], d) for s in samples for k in range(len(s))])
    tau = np.concatenate([s.tau.reshape(-1) for s in samples])
    return Y, tau


#: A payload fit below this mass, kg, is no payload: the logs do not show one.
MIN_PAYLOAD = 1e-3


def payload_map(robot, frame: str) -> tuple[int, np.ndarray]:
    """The frame's joint j and T (10 × 10): joint-frame parameters = T · frame parameters (exactly linear)."""
    fid = robot.frame_id(frame)
    f = robot.model.frames[fid]
    if f.parentJoint == 0:                      # on the fixed base: no joint carries it, no torque sees it
        moving = [fr.name for fr in robot.model.frames if fr.parentJoint > 0 and str(fr.type) == "BODY"]
        raise InputError("payload", f"frame '{frame}' is on the fixed base (joint 'universe'): a payload must be "
                                    f"carried by a moving link, e.g. {moving[-1] if moving else robot.end_effector!r}")
    base = np.array([1.0, 0, 0, 0, 1.0, 0, 1.0, 0, 0, 1.0])

    def to_joint(p):
        return f.placement.act(pin.Inertia.FromDynamicParameters(p)).toDynamicParameters()

    b0 = to_joint(base)
    T = np.column_stack([to_joint(base + np.eye(10)[k]) - b0 for k in range(10)])
    return f.parentJoint, T


#: Smallest singular value of the base regressor, relative to its largest, with each column scaled to what a
#: typical motion gives it, that counts as excited (a 60 s, 5-harmonic excitation of a UR5: 0.0099; the same
#: arm with one joint held still: 0.0019 or less; ``benchmarks/identification.py``).
MIN_EXCITATION = 3e-3


def _lstsq(A, b, names, what, typical=None):
    """OLS with standard errors; refuses data that does not excite every parameter.

    With ``typical`` (each column's RMS per state over random motions), the columns are scaled by
    it and a singular value below :data:`MIN_EXCITATION` times the largest counts as not excited: a
    joint that barely moves is refused, not fitted to noise. Without it, only an exactly
    rank-deficient A is.
    """
    col = np.linalg.norm(A, axis=0)
    zero = col <= 1e-12 * max(col.max(), 1e-300)
    unit = np.where(zero, 1.0, col)
    s = np.linalg.svd(A / unit, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    if typical is not None:
        st = np.linalg.svd(A / typical, compute_uv=False)
        excited = int((st >= MIN_EXCITATION * st[0]).sum())
    else:
        excited = int((s > 1e-8 * s[0]).sum())
    excited = min(excited, int((~zero).sum()))
    if excited < A.shape[1]:
        raise IdentificationError(f"the data excites only {excited} of the {A.shape[1]} {what}: run a longer or "
                                  "richer excitation (nsmo excite), moving every joint"
                                  + (f"; unexcited: {[names[i] for i in np.nonzero(zero)[0]][:8]}" if zero.any() else ""))
    Q, R = np.linalg.qr(A)
    x = sla.solve_triangular(R, Q.T @ b)
    res = b - A @ x
    dof = max(A.shape[0] - A.shape[1], 1)
    sigma2 = float(res @ res) / dof
    Rinv = sla.solve_triangular(R, np.eye(R.shape[0]))
    std = np.sqrt(sigma2 * (Rinv ** 2).sum(axis=1))
    return x, std, cond


def _weights(A, b, x, n):
    """Per-joint weights 1/σᵢ from the residual of a first fit (rows of joint i are i, i + n, ...)."""
    res = (b - A @ x).reshape(-1, n)
    sd = res.std(axis=0)
    sd = np.where(sd > 0, sd, max(sd.max(), 1e-12))
    return np.tile(1.0 / sd, res.shape[0])


def identify(robot, samples, *, method: str = "consistent", payload: str | None = None,
             regularization: float = 1e-4, load_friction: bool = False,
             stribeck_velocity: float | None = None, coulomb_velocity=None, stick_lead=None,
             offsets: bool = True) -> Identification:
    """Identify the arm's dynamic parameters (or a payload's) from samples of (q, q̇, q̈, τ).

    Args:
        robot: The nominal :class:`nsmo.Robot` (its URDF values are the prior and the start).
        samples: :class:`~nsmo.identify.data.Samples` (one per log), e.g. from
            :func:`~nsmo.identify.data.samples_from_log`.
        method: ``"ols"``, ``"wls"`` or ``"consistent"`` (module docstring).
        payload: A frame name: identify only a load rigidly attached there (10 parameters).
        load_friction: Fit friction that grows with the torque each joint carries, μ_i |τ_i| tanh(q̇_i/v_c) with
            μ ≥ 0 (harmonic drives'): on the whole arm beside the other terms (:func:`identify_arm`), in payload mode
            with the Coulomb change the load brings (:func:`identify_payload`).
        stribeck_velocity: Fit static friction above Coulomb's with this Stribeck velocity, rad/s (the whole arm;
            :func:`identify_arm`).
        regularization: λ of the consistent method's pull towards the URDF.
        coulomb_velocity: The smoothing velocity v_c of the Coulomb term to fit with (the whole arm): ``None`` (the
            model's), one number or one per joint (rad/s), or ``"auto"``: each joint's chosen from the data
            (:func:`fit_coulomb_velocity`). The identified robot carries it.
        stick_lead: Fit the Coulomb level with the stick–slip law sat((q̇ + T_s q̈)/v_c) (the whole arm; module
            docstring): its lead T_s, s, one or one per joint, or ``"auto"``; with ``coulomb_velocity="auto"`` both
            are chosen per joint from the data (:func:`fit_stick_slip`). Needs logs with a velocity column.
        offsets: Fit a constant torque offset per joint (the whole arm). They are in the prediction, not in the robot
            model: where the torque has no offset, leave them out (``False``), or the fit may trade one against
            the mass moments that the robot model keeps without it (docs/live.md).

    Raises:
        IdentificationError: The data does not excite every base parameter, or the SDP fails.
    """
    if method not in METHODS:
        raise InputError("method", f"expected one of {METHODS}, got {method!r}")
    samples = list(samples) if isinstance(samples, (list, tuple)) else [samples]
    if payload is not None:
        for key, value in (("stribeck_velocity", stribeck_velocity), ("coulomb_velocity", coulomb_velocity),
                           ("stick_lead", stick_lead), ("offsets", None if offsets else False)):
            if value is not None:
                raise InputError(key, "fitted on the whole arm, not with a payload")
        return identify_payload(robot, samples, payload, method=method, load_friction=load_friction)
    return identify_arm(robot, samples, method=method, regularization=regularization, load_friction=load_friction,
                        stribeck_velocity=stribeck_velocity, coulomb_velocity=coulomb_velocity, stick_lead=stick_lead,
                        offsets=offsets)


def _best_per_joint(Y, tau, robot, candidates, regressor_of, offsets: bool) -> np.ndarray:
    """For every candidate, the weighted least-squares fit (each joint's rows by 1/σ̂ᵢ of a first fit) on the base
    columns of the regressor ``regressor_of(candidate)`` (the offsets' only with ``offsets``); the index of the
    candidate that leaves each joint's rows the smallest RMS (n,)."""
    n = robot.n
    cols = [i for i in base_parameters(robot).independent if offsets or i < 13 * n]
    rms = np.empty((len(candidates), n))
    for k, c in enumerate(candidates):
        Yb = regressor_of(c)[:, cols]
        beta = np.linalg.lstsq(Yb, tau, rcond=None)[0]
        w = _weights(Yb, tau, beta, n)
        beta = np.linalg.lstsq(Yb * w[:, None], tau * w, rcond=None)[0]
        rms[k] = _rms((tau - Yb @ beta).reshape(-1, n))
    return np.argmin(rms, axis=0)


def fit_coulomb_velocity(robot, samples, candidates=COULOMB_VELOCITIES, stacked=None, offsets: bool = True) -> np.ndarray:
    r"""Each joint's smoothing velocity v_c,i of :math:`F_{c,i}\tanh(\dot q_i/v_{c,i})`, chosen from the data: for every
    candidate, the weighted least-squares fit (each joint's rows by 1/σ̂ᵢ of a first fit) with every joint's Coulomb
    column at that v_c; each joint takes the candidate that leaves its own rows the smallest RMS (its Coulomb
    column enters no other joint's rows). Not in the paper: a joint whose friction reaches its Coulomb level within
    a few mrad/s (a stiff gearbox, MuJoCo's ``frictionloss``) leaves, with the default 0.01 rad/s, a residual
    F_c (1 − tanh(|q̇|/v_c)) at slow sliding that the observer reads as a disturbance. ``stacked``: the samples'
    (Y, τ) from :func:`stack_samples`, if at hand; ``offsets``: fit the torque offsets too."""
    n = robot.n
    cand = np.array([positive_scalar(c, "coulomb_velocity") for c in candidates])
    Y, tau = stack_samples(robot, samples) if stacked is None else stacked
    return cand[_best_per_joint(Y, tau, robot, cand, lambda c: with_coulomb_velocity(Y, samples, np.full(n, c)), offsets)]


def fit_stick_slip(robot, samples, velocities=STICK_VELOCITIES, leads=STICK_LEADS, stacked=None,
                   offsets: bool = True) -> tuple[np.ndarray, np.ndarray]:
    r"""Each joint's velocity v_c,i and lead T_s,i of the stick–slip law
    :math:`F_{c,i}\,\mathrm{sat}((\dot q_i + T_{s,i}\ddot q_i)/v_{c,i})` (Karnopp 1985;
    :func:`nsmo.identify.regressor.stick_slip`), chosen from the data as :func:`fit_coulomb_velocity` chooses v_c: the
    weighted fit for every pair of the grid ``velocities`` × ``leads``, each joint taking the pair that leaves its
    own rows the smallest RMS. An entry of either may be one value for every joint or one per joint (a given v_c or
    T_s: a grid of one); ``offsets`` as for :func:`fit_coulomb_velocity`. Not in the paper. Returns (v_c, T_s), each
    (n,)."""
    n = robot.n
    vcs = [_stick_values(v, n, "coulomb_velocity", positive=True) for v in velocities]
    lds = [_stick_values(t, n, "stick_lead") for t in leads]
    pairs = [(v, t) for t in lds for v in vcs]
    Y, tau = stack_samples(robot, samples) if stacked is None else stacked
    best = _best_per_joint(Y, tau, robot, pairs, lambda p: with_stick_slip(Y, samples, *p), offsets)
    j = np.arange(n)
    return (np.array([pairs[k][0][i] for k, i in zip(best, j)]), np.array([pairs[k][1][i] for k, i in zip(best, j)]))


def _stick_values(value, n: int, name: str, positive: bool = False) -> np.ndarray:
    """One number for every joint, or n: finite, ≥ 0 (> 0 if ``positive``); else :class:`InputError`."""
    arr = per_joint(value, n)                              # None: not numbers, or another count
    if arr is None or not np.isfinite(arr).all() or (arr <= 0 if positive else arr < 0).any():
        raise InputError(name, f"expected one or {n} finite {'positive' if positive else 'non-negative'} numbers "
                               f"(s for a lead, rad/s for a velocity), got {value!r}")
    return arr


def stribeck_columns(robot, samples, v_s: float) -> np.ndarray:
    """Per joint, exp(−(q̇_i/v_s)²) tanh(q̇_i/v_c): the Stribeck term's column (static friction above Coulomb's at low
    speed), in the stacked rows' layout: (rows, n)."""
    n = robot.n
    v = np.concatenate([s.v.reshape(-1) for s in samples])
    out = np.zeros((len(v), n))
    rows = np.arange(len(v))
    out[rows, rows % n] = np.exp(-(v / v_s) ** 2) * np.tanh(v / robot.coulomb_velocity[rows % n])
    return out


def load_friction_columns(robot, samples, tau) -> np.ndarray:
    """Per joint, |τ_i| tanh(q̇_i/v_c) (friction that grows with the carried torque) and tanh(q̇_i/v_c) (a change
    of its Coulomb level), in the stacked rows' layout: (rows, 2n)."""
    n = robot.n
    v = np.concatenate([s.v.reshape(-1) for s in samples])
    rows = np.arange(len(tau))
    joint = rows % n
    out = np.zeros((len(tau), 2 * n))
    sgn = np.tanh(v / robot.coulomb_velocity[joint])
    out[rows, joint] = np.abs(tau) * sgn
    out[rows, n + joint] = sgn
    return out


def identify_payload(robot, samples, frame: str, *, method: str = "consistent",
                     load_friction: bool = False) -> Identification:
    """A load rigidly attached to ``frame`` (its 10 inertial parameters), the arm's own parameters known: the torque
    the arm's model leaves unexplained, fitted on the frame's parameters (OLS, WLS, or WLS then the SDP that keeps
    its pseudo-inertia ⪰ 0, Wensing et al. 2017). The mass, centre of mass and inertia about it come from
    ``pin.Inertia.FromDynamicParameters``. With ``load_friction`` the friction that the load changes is fitted
    with it: per joint a term in the carried torque, μ_i |τ_i| tanh(q̇_i/v_c) (μ ≥ 0, as harmonic drives' friction
    grows with the load), and a change of the Coulomb level. Measured on a simulated UR5 whose friction grows with the
    load (the case of ``tests/identify/test_drive.py``): without them a 3 kg load comes out 1.0 % heavy with its
    centre of mass 3.9 mm off, with them 5.2 % light and 8.2 mm off (the 12 extra terms trade off against the load's
    own); on public logs of a real arm the fit without them found 2.455 kg for a known 2.805 kg (−12.5 %). Try both
    on a load you know."""
    n = robot.n
    Y, tau = stack_samples(robot, samples)
    pi0 = standard_parameters(robot)
    nominal_res = (tau - Y @ pi0).reshape(-1, n)
    notes = []
    j, T = payload_map(robot, frame)
    A = Y[:, slice(10 * (j - 1), 10 * j)] @ T                     # frame parameters → torque
    b = tau - Y @ pi0
    names = tuple(f"{frame}.{p}" for p in INERTIAL)
    extra = ()
    if load_friction:                        # a gearbox's friction grows with the torque the load adds to it
        A = np.column_stack([A, load_friction_columns(robot, samples, tau)])
        extra = tuple(f"{jn}.{k}" for k in ("load_friction", "coulomb_change") for jn in robot.joint_names)
    k = A.shape[1]
    x, std, cond = _lstsq(A, b, names + extra, "payload parameters")
    if method != "ols":
        w = _weights(A, b, x, n)
        x, std, cond = _lstsq(A * w[:, None], b * w, names + extra, "payload parameters")
    if method == "consistent":
        _, R = np.linalg.qr(np.column_stack([A * w[:, None], b * w]))
        x, status = _sdp(R[:k, :k], R[:k, k], x, np.arange(k), [list(range(10))], list(range(10, 10 + n)), 0.0)
        notes.append(f"SDP status {status}")
    friction = x[10:]
    if load_friction:
        notes.append(f"load-dependent friction re-fitted with the payload: {np.round(friction[:n], 4).tolist()} of "
                     f"the carried torque, Coulomb changed by {np.round(friction[n:], 3).tolist()} N m")
    res = (b - A @ x).reshape(-1, n)
    x, std = x[:10], std[:10]
    mass = float(x[0])
    if mass > 0:
        inertia = pin.Inertia.FromDynamicParameters(np.asarray(x, dtype=float))
        com, I_c = np.array(inertia.lever), np.array(inertia.inertia)
    else:
        com = np.full(3, np.nan)
        I_c = np.array([[x[4], x[5], x[7]], [x[5], x[6], x[8]], [x[7], x[8], x[9]]])   # about the frame's origin
    spec = {"frame": frame, "mass": mass, "com": com.tolist(), "inertia": I_c.tolist()}
    ident = None
    if mass < MIN_PAYLOAD:
        notes.append(f"the logs show no payload on {frame}: the fit gives {mass:.3g} kg (less than "
                     f"{MIN_PAYLOAD * 1e3:g} g); log the arm carrying the load")
    else:
        try:
            ident = robot.modified(payload=spec)
        except (NsmoError, ValueError, RuntimeError) as exc:  # a non-physical OLS payload (negative mass, ...)
            notes.append(f"the identified payload is not physical ({exc})" +
                         ("" if method == "consistent" else "; use --method consistent"))
    return Identification(method, names, x, np.zeros(10), None, x, std, cond, _rms(nominal_res), _rms(res),
                          ident, spec, [float(np.linalg.eigvalsh(pseudo_inertia(x)).min())], notes,
                          friction if load_friction else None)


def _auto(value, name: str, n: int) -> bool:
    """Whether ``value`` asks for the data to choose (``"auto"``); another string is refused."""
    if isinstance(value, str):
        if value != "auto":
            raise InputError(name, f"expected 'auto', a number or {n} numbers, got {value!r}")
        return True
    return False


def _fit_model(robot, samples, stacked, coulomb_velocity, stick_lead, offsets: bool, notes: list):
    """The model to fit with and the stick–slip law's lead (``None``: the tanh law): the robot, or the robot with the
    Coulomb velocity asked for, and the lead asked for (``"auto"``: each joint's from the data, said in ``notes``)."""
    auto_v, auto_t = _auto(coulomb_velocity, "coulomb_velocity", robot.n), _auto(stick_lead, "stick_lead", robot.n)
    if stick_lead is None:
        if auto_v:
            coulomb_velocity = fit_coulomb_velocity(robot, samples, stacked=stacked, offsets=offsets)
            notes.append(f"Coulomb smoothing v_c chosen per joint from the data: {coulomb_velocity.tolist()} rad/s "
                         f"(of {list(COULOMB_VELOCITIES)})")
        return (robot if coulomb_velocity is None else robot.modified(coulomb_velocity=coulomb_velocity)), None
    vcs = STICK_VELOCITIES if auto_v else [robot.coulomb_velocity if coulomb_velocity is None else coulomb_velocity]
    leads = STICK_LEADS if auto_t else [stick_lead]
    vc, lead = fit_stick_slip(robot, samples, vcs, leads, stacked, offsets)
    chosen = " and ".join(w for w, a in (("v_c", auto_v), ("T_s", auto_t)) if a)
    notes.append(f"Coulomb friction fitted with the stick-slip law F_c sat((v + T_s a)/v_c) (in the prediction; the "
                 f"robot model keeps F_c tanh(v/v_c)): v_c {np.round(vc, 5).tolist()} rad/s, T_s "
                 f"{np.round(lead, 5).tolist()} s" + (f" ({chosen} chosen per joint from the data)" if chosen else "")
                 + "; for the observers identify with the tanh law (no --stick-lead): its parameters are the best in "
                   "the model they evaluate (docs/live.md)")
    return robot.modified(coulomb_velocity=vc), lead


def identify_arm(robot, samples, *, method: str = "consistent", regularization: float = 1e-4,
                 load_friction: bool = False, offsets: bool = True,
                 stribeck_velocity: float | None = None, coulomb_velocity=None, stick_lead=None) -> Identification:
    """The arm's rigid-body parameters, rotor inertia, friction and torque offsets on the base parameters (OLS, WLS,
    or the physically consistent SDP of Wensing et al. 2017 with a pull of weight ``regularization`` towards the
    URDF).

    With ``load_friction``, per joint a friction that grows with the torque the joint carries,
    μ_i |τ_i| tanh(q̇_i/v_c), μ ≥ 0, is fitted beside them (:attr:`Identification.load_friction`; in the prediction,
    not in the robot model, which has no such term). The offsets τ_0 make the Coulomb friction direction-dependent
    (F_c + τ_0 forwards, F_c − τ_0 backwards); ``offsets=False`` leaves them out (symmetric friction). With a
    ``stribeck_velocity`` v_s (rad/s), static friction above Coulomb's is fitted too, the Stribeck term
    ΔF_s,i exp(−(q̇_i/v_s)²) tanh(q̇_i/v_c), ΔF_s ≥ 0 (its levels: :attr:`Identification.stribeck`). With a
    ``coulomb_velocity`` (one, one per joint, or ``"auto"``: :func:`fit_coulomb_velocity`) the fit, and the
    identified robot, take that v_c; the nominal model's error is still its own. With a ``stick_lead`` the Coulomb
    columns follow the stick–slip law (:func:`fit_stick_slip`; :attr:`Identification.stick_lead`)."""
    n = robot.n
    notes = []
    Y0, tau = stack_samples(robot, samples)
    nominal = robot
    robot, lead = _fit_model(robot, samples, (Y0, tau), coulomb_velocity, stick_lead, offsets, notes)
    if lead is not None:
        Y = with_stick_slip(Y0, samples, robot.coulomb_velocity, lead)
    else:
        Y = Y0 if robot is nominal else with_coulomb_velocity(Y0, samples, robot.coulomb_velocity)
    pi0 = standard_parameters(robot)
    nominal_res = (tau - Y0 @ pi0).reshape(-1, n)
    base = base_parameters(robot)
    fixed = set(base.unidentifiable) | (set() if offsets else set(range(13 * n, 14 * n)))
    independent = [i for i in base.independent if i not in fixed]
    L = load_friction_columns(robot, samples, tau)[:, :n] if load_friction else np.zeros((len(tau), 0))
    if stribeck_velocity is not None:
        L = np.column_stack([L, stribeck_columns(robot, samples, positive_scalar(stribeck_velocity,
                                                                                 "stribeck_velocity"))])
    names = tuple(parameter_names(robot))
    extra_names = ([f"{j}.load_friction" for j in robot.joint_names] if load_friction else []) + \
        ([f"{j}.stribeck" for j in robot.joint_names] if stribeck_velocity is not None else [])
    Yb = np.column_stack([Y[:, independent], L])
    base_names = [names[i] for i in independent] + extra_names
    rows = [list(base.independent).index(i) for i in independent]     # the base parameters kept, in P's rows
    # a load column's typical size: its RMS per sample over the data (the left-out parameters' columns are zero or
    # multiply a zero prior, so the target stays τ)
    size = np.linalg.norm(L, axis=0) / np.sqrt(max(len(tau) // n, 1))
    typical = np.concatenate([base.scale[rows], np.where(size > 0, size, 1.0)])   # a zero column: "not excited"
    beta, std, cond = _lstsq(Yb, tau, base_names, "base parameters", typical)
    w = np.ones(len(tau))
    if method != "ols":
        w = _weights(Yb, tau, beta, n)
        beta, std, cond = _lstsq(Yb * w[:, None], tau * w, base_names, "base parameters")
    mu = beta[len(independent):]
    if method == "consistent":
        # unidentifiable (and left-out) parameters stay at the URDF's values (constants in the SDP)
        keep = np.array([i for i in range(Y.shape[1]) if i not in fixed])
        YL = np.column_stack([Y[:, keep], L])
        _, R = np.linalg.qr(np.column_stack([YL * w[:, None], tau * w]))
        k = YL.shape[1]
        bodies = [[10 * jb + i for i in range(10)] for jb in range(n)]
        pi_x = np.concatenate([pi0, np.zeros(L.shape[1])])
        cols = np.concatenate([keep, Y.shape[1] + np.arange(L.shape[1])])
        # armature, viscous and Coulomb friction, μ and ΔF_s are not negative
        nonneg = list(range(10 * n, 13 * n)) + list(Y.shape[1] + np.arange(L.shape[1]))
        sol, status = _sdp(R[:k, :k], R[:k, k], pi_x, cols, bodies, nonneg, regularization)
        pi = pi0.copy()
        pi[keep], mu = sol[:len(keep)], sol[len(keep):]
        notes.append(f"SDP status {status}")
    else:
        # the URDF's values changed as little as possible (least norm) to give the identified base parameters
        P = base.P[rows]
        pi = pi0 + np.linalg.pinv(P) @ (beta[:len(independent)] - P @ pi0)
    res = (tau - Y @ pi - L @ mu).reshape(-1, n)
    eig = [float(np.linalg.eigvalsh(pseudo_inertia(pi[10 * jb:10 * jb + 10])).min()) for jb in range(n)]
    ident = None
    try:
        inertias = [pin.Inertia.FromDynamicParameters(pi[10 * jb:10 * jb + 10]) for jb in range(n)]
        o = 10 * n
        ident = robot.modified(inertias=inertias, armature=pi[o:o + n], viscous=pi[o + n:o + 2 * n],
                               coulomb=pi[o + 2 * n:o + 3 * n], name=robot.name)
    except (NsmoError, ValueError, RuntimeError) as exc:  # negative mass or friction from an unconstrained fit
        notes.append(f"the identified parameters are not physical ({exc}); use --method consistent")
    if min(eig) < -1e-9:
        notes.append(f"bodies with a pseudo-inertia that is not positive semidefinite: "
                     f"{[robot.link_names[jb] for jb in range(n) if eig[jb] < -1e-9]} (not physical)")
    offs = pi[13 * n:]
    if np.any(np.abs(offs) > 0):
        notes.append(f"torque offsets {np.round(offs, 4).tolist()} N m (in the prediction; not part of the robot model)")
    extra = {"load_friction": mu[:n] if load_friction else None,
             "stribeck": mu[n * load_friction:] if stribeck_velocity is not None else None}
    for key, what in (("load_friction", "load-dependent friction {} of the carried torque"),
                      ("stribeck", "static friction {} N m above Coulomb's (Stribeck)")):
        if extra[key] is not None:
            notes.append(what.format(np.round(extra[key], 4).tolist()) + " (in the prediction; not part of the "
                                                                         "robot model)")
    return Identification(method, names, pi, pi0, base, beta, std, cond, _rms(nominal_res), _rms(res), ident, None,
                          eig, notes, extra["load_friction"], extra["stribeck"], stribeck_velocity, tuple(base_names),
                          robot.coulomb_velocity.copy(), lead)


def _sdp(Rk, z, pi0, keep, body_cols, nonneg, reg):
    """min ‖R x − z‖² + reg ‖C (x − π₀)‖² over the parameters ``keep`` (the others fixed at π₀), with every
    body's pseudo-inertia J ⪰ 0 and mass ≥ ε, and the ``nonneg`` parameters ≥ 0 (cvxpy: Clarabel, then SCS).
    C holds each parameter's column norm of R (floored at 10⁻³ of the largest)."""
    import cvxpy as cp

    index = {int(c): i for i, c in enumerate(keep)}
    A = [pseudo_inertia(np.eye(10)[k]) for k in range(10)]
    col = np.linalg.norm(Rk, axis=0)
    c = np.maximum(col, 1e-3 * col.max())
    x = cp.Variable(len(keep))
    x0 = np.asarray(pi0, dtype=float)[keep]

    def entry(i):
        return x[index[i]] if i in index else float(pi0[i])

    cons = []
    for cols in body_cols:
        S = cp.Variable((4, 4), PSD=True)
        cons += [S == sum(entry(cols[k]) * A[k] for k in range(10))]
        if cols[0] in index:
            cons.append(x[index[cols[0]]] >= _MIN_MASS)
    nn = [index[i] for i in nonneg if i in index]
    if nn:
        cons.append(x[nn] >= 0)
    s = max(float(np.linalg.norm(z)), 1e-12)
    cost = (cp.sum_squares(Rk @ x - z) + reg * cp.sum_squares(cp.multiply(c, x - x0))) / s**2
    prob = cp.Problem(cp.Minimize(cost), cons)
    status = "not solved"
    for solver in ("CLARABEL", "SCS"):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                prob.solve(solver=solver)
            status = prob.status
            if prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and x.value is not None:
                return np.asarray(x.value), status
        except cp.error.SolverError as exc:
            status = f"{solver}: {exc}"
    raise IdentificationError("the physically consistent identification (SDP) could not be solved; try "
                              "--method wls, or more and richer data", status=status)


def _rms(res: np.ndarray) -> np.ndarray:
    return np.sqrt((res ** 2).mean(axis=0))
