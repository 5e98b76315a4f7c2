r"""Where and how hard: a single contact's link, point and force from the estimated disturbance alone.

Not in the paper, whose Strategy 2 is told the obstacle's side. This is the isolation and identification step of
Haddadin, De Luca and Albu-Schäffer's pipeline (T-RO 2017, Sec. V–VI), with the candidate-point search of the contact
particle filter (Manuelli & Tedrake, IROS 2016) made exhaustive over a sampled surface, and no sensor but the encoders.

A single contact at a point p of the arm's surface, with a force F there, gives the joint torque

.. math::  \tau_d = J_p(q)^T F.   \qquad (I1)

:class:`ContactIsolator` searches the candidate points of a :class:`nsmo.model.surface.ContactSurface` for the p whose
torque fits :math:`\hat\tau_d` best. Each joint is weighted by the estimate's uncertainty there,
:math:`\sigma_i = \tau_{s,i} + \kappa|\hat\tau_{d,i}|`: the calibrated band (what the estimate does without contact)
plus a share κ of the estimate itself (a contact makes the arm accelerate and so excites the model error in
proportion; κ = 0.1 by default), :math:`W = \mathrm{diag}(1/\sigma)`. The contact is frictionless: F lies along the
surface's outward normal n(p), :math:`F = s f n(p)` with f ≥ 0 and s = −1 for a push (a body presses into the arm)
or +1 for a pull (a rope, a tether). Over the samples t = 1 … T of a flagged interval, the point fixed on its link and
the magnitude free per sample,

.. math::  c(p) = \sum_t \min_{f_t \ge 0} \| W_t(\hat\tau_{d,t} - f_t\, J_p(q_t)^T s\, n_t(p)) \|^2,  \qquad (I2)

:math:`p^\star = \arg\min_p c(p)` and :math:`F_t = f_t s\, n_t(p^\star)` (compiled:
:func:`nsmo.detect._kernels.contact_costs`). Three checks say when the answer is not to be trusted, and it is then
reported as unresolved, with the reason, not guessed:

* **the link**: k is the most distal joint whose :math:`|\hat\tau_{d,k}|` stays out of its band (the median over the
  samples fitted); only the links of joints k and after are searched (a contact on link j loads no joint after j;
  ``search = "all"`` searches every link, and :attr:`ContactEstimate.link_costs` gives each link's best c(p): how
  well the link can explain τ̂_d at all, which ``benchmarks/isolation_bound.py`` turns into what any choice of link
  from τ̂_d could achieve);
* **one contact explains it**: the residual :math:`\hat\tau_d - J_p^T F` stays within ``fit_tolerance`` σ (5) on every
  joint and sample; if not (two contacts at once, whose sum turns in joint space as they come and go; a contact off
  the surface), the single-contact hypothesis fails;
* **the point is determined**: every candidate with :math:`c(p) \le c(p^\star) + T\epsilon^2` (ε = ``tolerance``, 1 σ
  per sample) fits as well; if those lie farther than ``resolution`` (3 cm) from p*, or on another link, the point
  (or the link) is ambiguous. A contact on the first links is: k < 3 joint torques cannot fix a point's two surface
  coordinates and a magnitude. So is one on a link whose surface is coaxial with its own joint (a normal push passes
  through the axis and loads that joint not at all), where it meets the link before it.

What encoders cannot tell: a push at p and a pull where the force's line of action leaves the link (on a capsule, the
point opposite) give the same torque, so whether the contact pushes or pulls is an input (``contact``). For
Strategy 2 (``phi_p = "isolated"``) it sets the obstacle's side: φ_p,i = sgn τ_i for a push (the obstacle sits where the
force comes from), −sgn τ_i for a pull, with τ = J_pᵀF the fitted torque (:meth:`ContactIsolator.side`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .._checks import as_vector
from ..errors import ConfigError, InputError, NsmoError
from ..model.surface import ContactSurface
from . import _kernels

__all__ = ["CONTACTS", "SEARCHES", "ContactEstimate", "ContactIsolator", "default_surface", "isolate_intervals"]

#: The contact kinds: the sign s of F = s f n(p) (a push presses into the surface, a pull draws out of it).
CONTACTS = {"push": -1.0, "pull": 1.0}
#: Which links a fit searches (ContactIsolator's ``search``).
SEARCHES = ("distal", "all")


@dataclass(frozen=True)
class ContactEstimate:
    """One contact's estimate over a set of samples (world axes at the sample of the largest estimate, ``peak``).

    Attributes:
        resolved: Whether link and point are determined and one contact explains τ̂_d (else ``reason`` says why).
        reason: Empty when resolved.
        link, joint: The contact's link and the index of the joint that moves it (``None`` and −1 when no joint's
            estimate leaves its band).
        point, normal: The contact point (m) and the surface's outward normal there, in world axes.
        local: The point in the frame of ``joint``.
        force: F at the peak sample, N, world axes.
        torque: J_pᵀF at the peak sample, N m: the part of τ̂_d the contact explains.
        residual: The largest |τ̂_d − J_pᵀF| / σ over the joints and samples (module docstring).
        spread: How far from the point the candidates lie that fit as well, m.
        samples: How many samples the fit used; peak: the index (into the samples given) of the peak sample.
        link_costs: Per joint, the smallest c(p) of eq. (I2) over the candidates on its link (NaN where its link was
            not searched, or has no candidate).
    """

    resolved: bool
    reason: str
    link: str | None
    joint: int
    point: np.ndarray
    normal: np.ndarray
    local: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    residual: float
    spread: float
    samples: int
    peak: int
    link_costs: np.ndarray

    def as_dict(self) -> dict:
        """The estimate as plain numbers, ``None`` where there is none (what a run's ``metrics.json`` records)."""
        def num(x, digits=5):
            x = np.asarray(x, dtype=float)
            return None if not np.isfinite(x).all() else np.round(x, digits).tolist()

        return {"resolved": self.resolved, "reason": self.reason, "link": self.link,
                **{k: num(getattr(self, k)) for k in ("point", "normal", "local", "force", "torque")},
                "force_n": num(np.linalg.norm(self.force), 3), "residual": num(self.residual, 4),
                "spread_m": num(self.spread, 4), "samples": self.samples}


def _samples(q, tau_hat, n: int) -> tuple[np.ndarray, np.ndarray]:
    q2, t2 = np.atleast_2d(np.asarray(q, dtype=float)), np.atleast_2d(np.asarray(tau_hat, dtype=float))
    if q2.shape != t2.shape or q2.ndim != 2 or q2.shape[1] != n or len(q2) == 0:
        raise InputError("q, tau_hat", f"contact isolation needs both as (T, {n}) (or ({n},)), got {np.shape(q)} "
                                       f"and {np.shape(tau_hat)}")
    if not (np.isfinite(q2).all() and np.isfinite(t2).all()):
        raise InputError("q, tau_hat", "contact isolation needs finite values (NaN or inf given)")
    return q2, t2


def default_surface(robot, radius: float = 0.05, spacing: float = 0.01) -> ContactSurface:
    """The robot's URDF ``<collision>`` geometry if it has some on its moving links, else a capsule of ``radius``
    per link (:meth:`ContactSurface.capsules`); a moving link without collision geometry gets its capsule."""
    capsules = ContactSurface.capsules(robot, radius, spacing)
    if robot.urdf is None:
        return capsules
    try:
        mesh = ContactSurface.collision(robot, spacing)
    except (NsmoError, RuntimeError, ValueError, OSError):   # none on a moving link, or meshes that do not load
        return capsules
    bare = np.isin(capsules.joint, np.setdiff1d(np.arange(robot.n), mesh.joint))
    if not bare.any():
        return mesh
    return ContactSurface(np.concatenate([mesh.joint, capsules.joint[bare]]),
                          np.vstack([mesh.points, capsules.points[bare]]),
                          np.vstack([mesh.normals, capsules.normals[bare]]), mesh.link_names, spacing)


class ContactIsolator:
    """The single-contact fit of eq. (I2) for one robot, with its Pinocchio ``Data`` and buffers made once.

    Args:
        robot: The :class:`nsmo.Robot` (the model's kinematics).
        threshold: τ_s per joint, N m (the calibrated band: the floor of the uncertainty σ that weights the fit and
            judges its residual; which joints stand out).
        surface: The candidate points (default :func:`default_surface`).
        contact: ``"push"`` (default) or ``"pull"``.
        relative: κ of the estimate's uncertainty σ_i = τ_s,i + κ |τ̂_d,i| (default 0.1: a contact excites the model
            error, so a large estimate is trusted to about a tenth of itself).
        resolution: The largest spread of equally good points of a resolved estimate, m (default 0.03).
        tolerance: ε of the point check, in σ per sample (default 1).
        fit_tolerance: The largest residual, in σ, that one contact may leave (default 5).
        max_samples: At most this many samples of a set are fitted (evenly spaced; default 30).
        search: ``"distal"`` (default): the links of the most distal joint that stands out and after; ``"all"``: every
            link (what the link check and :attr:`ContactEstimate.link_costs` then compare).
    """

    def __init__(self, robot, threshold, surface: ContactSurface | None = None, *, contact: str = "push",
                 relative: float = 0.1, resolution: float = 0.03, tolerance: float = 1.0, fit_tolerance: float = 5.0,
                 max_samples: int = 30, search: str = "distal"):
        n = robot.n
        self.threshold = as_vector(threshold, n, "threshold")
        if (self.threshold <= 0).any():
            raise ConfigError("argument", "threshold", self.threshold.tolist(), "a positive τ_s per joint, N m")
        if contact not in CONTACTS:
            raise ConfigError("argument", "contact", contact, f"one of {sorted(CONTACTS)}")
        for key, val in (("resolution", resolution), ("tolerance", tolerance), ("fit_tolerance", fit_tolerance),
                         ("relative", relative)):
            if not (isinstance(val, (int, float)) and np.isfinite(val) and val >= 0) or (val == 0 and key != "relative"):
                raise ConfigError("argument", key, val, "a positive number" if key != "relative" else "a number >= 0")
        if not (isinstance(max_samples, int) and max_samples >= 1):
            raise ConfigError("argument", "max_samples", max_samples, "a positive whole number")
        if search not in SEARCHES:
            raise ConfigError("argument", "search", search, " or ".join(f"'{x}'" for x in SEARCHES))
        self.surface = default_surface(robot) if surface is None else surface
        if self.surface.joint.max() >= n:
            raise ConfigError("argument", "surface", self.surface.joint.max(), f"points on joints 0 … {n - 1}")
        self.robot, self.n, self.contact, self.sign = robot, n, contact, CONTACTS[contact]
        self.resolution, self.tolerance, self.max_samples = float(resolution), float(tolerance), max_samples
        self.relative, self.fit_tolerance = float(relative), float(fit_tolerance)
        self.search = search
        self._model = robot.model
        self._data = robot.model.createData()
        self._jid = [next(j for j in range(1, self._model.njoints) if self._model.joints[j].idx_v == c) for c in range(n)]
        # The joints' rotations, origins and Jacobians at each fitted sample (slot), computed once per sample
        m = max_samples
        self._R, self._o, self._J = np.zeros((m, n, 3, 3)), np.zeros((m, n, 3)), np.zeros((m, n, 6, n))
        s = self.surface
        # The candidates when joint k is the most distal that stands out: the points of links k, k+1, ...
        # ordered by link (stable: a surface built link by link keeps its order), so that each link's candidates form
        # one run and its best cost is one reduceat
        self._cand, self._groups = [], []
        for k in range(n):
            idx = np.flatnonzero(s.joint >= k)
            idx = idx[np.argsort(s.joint[idx], kind="stable")]
            pj = np.ascontiguousarray(s.joint[idx])
            self._cand.append((idx, pj, np.ascontiguousarray(s.points[idx]), np.ascontiguousarray(s.normals[idx])))
            starts = np.flatnonzero(np.r_[True, pj[1:] != pj[:-1]]) if len(pj) else np.zeros(0, dtype=int)
            self._groups.append((starts, pj[starts]))
        N = len(s.joint)
        self._cost, self._mag, self._peak_mag = np.zeros(N), np.zeros(N), np.zeros(N)
        _kernels.contact_costs(self._R[0], self._J[0], np.zeros(1, dtype=s.joint.dtype), s.points[:1], s.normals[:1],
                               -1.0, np.ones(n), np.zeros(n), self._cost[:1], self._mag[:1])   # compile once, here

    def _kinematics(self, q: np.ndarray, slot: int) -> None:
        pin.computeJointJacobians(self._model, self._data, q)
        R, o, J = self._R[slot], self._o[slot], self._J[slot]
        for c, jid in enumerate(self._jid):
            M = self._data.oMi[jid]
            R[c], o[c] = M.rotation, M.translation
            J[c] = pin.getJointJacobian(self._model, self._data, jid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    def _unit_torque(self, joint: int, local_p, local_n, slot: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(J_pᵀ s n, world point, world normal) of one surface point at the sample of ``slot``."""
        R, o, J = self._R[slot, joint], self._o[slot, joint], self._J[slot, joint]
        g = self.sign * (R @ local_n)
        rho = R @ local_p
        m = np.array([rho[1] * g[2] - rho[2] * g[1], rho[2] * g[0] - rho[0] * g[2], rho[0] * g[1] - rho[1] * g[0]])
        return J[:3].T @ g + J[3:].T @ m, o + rho, R @ local_n

    def fit(self, q, tau_hat) -> ContactEstimate:
        """The single contact of eq. (I2) that best explains τ̂_d over these samples (q, tau_hat: (T, n) or (n,)).

        Of the samples given, those whose largest |τ̂_d,i|/τ_s,i is at least half the set's largest are fitted (at most
        ``max_samples``, evenly spaced): the contact's core, not the observer's rise and decay around it.
        """
        q2, t2 = _samples(q, tau_hat, self.n)
        z = np.abs(t2) / self.threshold
        level = z.max(axis=1)
        use = np.flatnonzero(level >= 0.5 * level.max())
        if len(use) > self.max_samples:
            use = use[np.round(np.linspace(0, len(use) - 1, self.max_samples)).astype(int)]
        stand = np.flatnonzero(np.median(z[use], axis=0) > 1.0)
        if level.max() <= 1.0 or len(stand) == 0:
            return self._none(f"no joint's estimate leaves its band (largest {level.max():.2f} τ_s)", len(q2))
        k = int(stand[-1])
        peak = int(use[np.argmax(level[use])])
        W = 1.0 / (self.threshold + self.relative * np.abs(t2[use]))       # 1/σ per sample and joint
        idx, pj, pts, nrm = self._cand[0 if self.search == "all" else k]
        if len(idx) == 0:
            return self._none(f"the surface has no point on the links from {self.surface.link_names[k]} on", len(q2))
        cost, mag = self._cost[:len(idx)], self._mag[:len(idx)]
        cost[:] = 0.0
        slot_of_peak = int(np.flatnonzero(use == peak)[0])
        for slot, (w, t) in enumerate(zip(W, use)):
            self._kinematics(q2[t], slot)
            _kernels.contact_costs(self._R[slot], self._J[slot], pj, pts, nrm, self.sign, w, w * t2[t], cost, mag)
            if t == peak:
                self._peak_mag[:len(idx)] = mag
        best = int(np.argmin(cost))
        j = int(pj[best])
        residual, worst = 0.0, 0
        for slot, (w, t) in enumerate(zip(W, use)):
            a = self._unit_torque(j, pts[best], nrm[best], slot)[0]
            f = max(float((w * a) @ (w * t2[t])), 0.0) / max(float((w * a) @ (w * a)), 1e-300)
            r = np.abs(w * (t2[t] - f * a))
            if r.max() > residual:
                residual, worst = float(r.max()), int(np.argmax(r))
        # Where the candidates lie that fit as well (within one σ per sample), at the peak sample.
        a, p_best, n_best = self._unit_torque(j, pts[best], nrm[best], slot_of_peak)
        good = np.flatnonzero(cost <= cost[best] + len(use) * self.tolerance**2)
        R, o = self._R[slot_of_peak], self._o[slot_of_peak]
        world = np.einsum("kij,kj->ki", R[pj[good]], pts[good]) + o[pj[good]]
        spread = float(np.linalg.norm(world - p_best, axis=1).max())
        f_peak = float(self._peak_mag[best])
        reason = ""
        if residual > self.fit_tolerance:
            reason = (f"one contact does not explain the estimate: {residual:.1f} σ left on joint "
                      f"'{self.robot.joint_names[worst]}' (two contacts at once, or one off the arm's surface)")
        elif spread > self.resolution or len(np.unique(pj[good])) > 1:
            links = " and ".join(self.surface.link_names[i] for i in np.unique(pj[good]))
            reason = (f"the point is ambiguous: points up to {spread * 100:.0f} cm apart fit as well; only joints up "
                      f"to '{self.robot.joint_names[k]}' feel the contact" if spread > self.resolution else
                      f"the link is ambiguous: points on {links} fit as well (their surfaces meet there)")
        link_costs = np.full(self.n, np.nan)
        starts, links = self._groups[0 if self.search == "all" else k]
        link_costs[links] = np.minimum.reduceat(cost, starts)
        return ContactEstimate(not reason, reason, self.surface.link_names[j], j, p_best, n_best, pts[best].copy(),
                               self.sign * f_peak * n_best, f_peak * a, residual, spread, len(use), peak, link_costs)

    def _none(self, reason: str, T: int) -> ContactEstimate:
        nan = np.full(3, np.nan)
        return ContactEstimate(False, reason, None, -1, nan, nan, nan, nan, np.zeros(self.n), 0.0, np.inf, T, 0,
                               np.full(self.n, np.nan))

    def explained(self, q, tau_hat) -> np.ndarray | None:
        """The joint torque J_pᵀF of the contact fitted to one sample (the part of τ̂_d a single contact explains:
        the identified direction the retract and admittance reactions follow with ``phi_p = "isolated"``), or
        ``None`` if no joint stands out or one contact does not explain the estimate."""
        est = self.fit(q, tau_hat)
        return est.torque if est.joint >= 0 and est.residual <= self.fit_tolerance else None

    def side(self, q, tau_hat) -> np.ndarray | None:
        """The obstacle's side φ_p for Strategy 2 from the contact fitted to one sample: sgn of the fitted torque
        J_pᵀF for a push, its opposite for a pull; 0 on joints it does not load; ``None`` if no joint stands out."""
        est = self.fit(q, tau_hat)
        if est.joint < 0:
            return None
        tau = est.torque
        side = np.where(np.abs(tau) > 1e-6 * self.threshold, np.sign(tau), 0.0)
        return side if self.contact == "push" else -side


def isolate_intervals(isolator: ContactIsolator, q, tau_hat, flags,
                      limit: int | None = None) -> list[tuple[int, int, ContactEstimate]]:
    """One :class:`ContactEstimate` per flagged interval of a record: (first, last + 1 sample, estimate), with q and
    tau_hat (steps x n) and flags (steps x n, or steps: any joint up); the first ``limit`` intervals only, if given."""
    q2, t2 = _samples(q, tau_hat, isolator.n)
    up = np.asarray(flags, dtype=bool)
    up = up.any(axis=1) if up.ndim == 2 else up
    if up.shape != (len(q2),):
        raise InputError("flags", f"contact isolation needs {len(q2)} rows, got shape {np.shape(flags)}")
    edges = np.flatnonzero(np.diff(np.concatenate([[0], up.astype(np.int8), [0]])))
    spans = list(zip(edges[::2], edges[1::2]))[:limit]
    return [(int(a), int(b), isolator.fit(q2[a:b], t2[a:b])) for a, b in spans]
