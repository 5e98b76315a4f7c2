r"""The reactions a safety engineer asks for, beside the paper's Strategies 1 and 2 (not in the paper).

Haddadin, De Luca and Albu-Schäffer, "Robot Collisions: A Survey on Detection, Isolation, and Identification"
(T-RO 2017, Sec. VII) list what an arm may do once a collision is detected; IEC 60204-1 names the stop
categories. With the flag of :mod:`nsmo.detect.flag` up, :class:`SafetyReaction` gives the reference (and says
when the command is the gravity torque alone, and when the brakes engage), for ``strategy`` =

* ``"stop0"`` — category 0: the command drops at once to the gravity-holding torque :math:`G(\hat q)` (never to
  zero on an arm that carries its weight) and the brakes engage (:attr:`SafetyReaction.brake`);
* ``"stop1"`` — category 1: a controlled stop, then torque off (:math:`G(\hat q)` and the brakes) once the stop's
  reference is at rest (at T below);
* ``"stop2"`` — category 2: a controlled stop, then the pose held under control;
* ``"retract"`` — the controlled stop plus a move along the estimated disturbance,
  :math:`d = \hat\tau_c/\|\hat\tau_c\|` at the flag, by ``retract_distance`` (joint-space norm, rad), then hold;
* ``"float"`` — :math:`u = G(\hat q)`: zero stiffness, the arm yields to the push and keeps its weight;
* ``"admittance"`` — the controlled stop plus an offset through a virtual mass–damper per joint,
  :math:`M\ddot\Delta + D\dot\Delta = \tau_e`, driven by what stands above the threshold,
  :math:`\tau_{e,i} = \operatorname{sgn}\hat\tau_{c,i}\max(|\hat\tau_{c,i}| - \tau_{s,i}, 0)`, with
  :math:`|\dot\Delta_i|` at most ``retract_speed`` and the joint's velocity limit: the arm yields along the
  disturbance while it lasts. (Driven by all of :math:`\hat\tau_c`, the yield's own model error feeds back: on
  the paper arm it ran away at its effort limits.)

:math:`\hat\tau_c` is the disturbance the reaction acts on: :math:`\hat\tau_d`, or :math:`\hat\tau_d - b(t)` with a
centred band. The **controlled stop** takes the velocity :math:`\dot q_0` the arm had at the flag to zero at the
deceleration ``stop_decel`` :math:`a_i` per joint, every joint in the same time
:math:`T = \max_i |\dot q_{0,i}|/a_i` (so the arm stops along the path it was on):
:math:`q_r(t) = q_0 + \dot q_0 (t - t^2/2T)` for :math:`t < T`. Retract's move follows a trapezoid in
:math:`s` (acceleration :math:`\min_i a_i/|d_i|`, top speed ``retract_speed`` and no joint above its velocity
limit), added to the stop. On drives that limit the torque rate R_i both are smooth (docs/reactions.md), and
retract's top speed is also held to what the controller's feedback can follow: a reference running away from an arm
held back (by the obstacle it just met) at ṡ asks the feedback for a torque slewing at :math:`M_{ii} k_i |d_i|
\dot s` (k_i the controller's position gain), kept to :data:`RETRACT_RATE_SHARE` of R_i (not in the paper). The
admittance's offset is held the same way on such drives: :math:`M_{ii} k_i |\dot\Delta_i|` and
:math:`M_{ii} c_i |\ddot\Delta_i|` (c_i the velocity gain, the sum of the poles) each within that share of R_i;
without it, its virtual mass answers a step of τ̂_d with a step of acceleration that the drives cannot follow. What
happens once the flag has fallen is :class:`nsmo.control.reaction.Protection`'s (``resume``).
"""

from __future__ import annotations

import numpy as np

from ..detect import ProtectionParams
from . import _kernels

__all__ = ["SafetyReaction", "RETRACT_RATE_SHARE"]

#: On drives that limit the torque rate R_i: the share of it retract's move may ask of the controller's feedback,
#: M_ii(q) k_i |d_i| ṡ ≤ share × R_i, k_i the controller's position gain (docs/reactions.md: on the franka-sim FR3,
#: retract at its 0.5 rad/s default rang back into the wall after the faster sweep's impact).
RETRACT_RATE_SHARE = 0.5


class SafetyReaction:
    """One of the reactions of this module for n joints: :meth:`begin` at the flag, :meth:`step` every period.

    Args:
        params: :class:`~nsmo.detect.ProtectionParams` with ``strategy`` one of
            :data:`nsmo.detect.REACTIONS`.
        dt: Control period, s.
        v_max: The joints' velocity limits, rad/s (``inf`` where none; default none).

    Attributes (valid after :meth:`begin`):
        gravity_only: Whether the command is the gravity torque alone this period (stop0, stop1 at rest, float).
        brake: Whether the brakes are to engage (stop0, stop1 at rest).
        done: Whether the reaction's motion is over (the arm stopped, retracted, or the push has ended): only then
            may the task resume.
        reference: The (3, n) reference (q, q̇, q̈) of the last :meth:`step` (a buffer the next one overwrites).
    """

    def __init__(self, params: ProtectionParams, dt: float, v_max: np.ndarray | None = None):
        self.kind = params.reaction
        self.p, self.dt, n = params, float(dt), params.n
        self.v_max = np.full(n, np.inf) if v_max is None else np.asarray(v_max, dtype=float)
        self._S = np.zeros((7, n))
        self._S[5], self._S[6] = 1.0 / params.admittance_mass, params.admittance_damping
        self._yield_speed = np.minimum(self.v_max, params.retract_speed)      # admittance's |Δ̇| cap
        self._no_push = np.zeros(n)
        self._P = np.zeros(7)
        #: With drives that limit the torque rate: a callable q -> the largest jerk per joint (rad/s³) the drives
        #: can follow there (their rate limits over M(q)'s diagonal); the controlled stop is then smooth.
        self.stop_jerk = None
        #: With drives that limit the torque rate: the controller's position gain per joint (rad/s² per rad; the
        #: product of its poles), which caps retract's speed so that its feedback stays within the rate (below), and
        #: its velocity gain (1/s; the sum of the poles), which with it caps the admittance's Δ̇ and Δ̈.
        self.stiffness = self.damping = None
        self._yield_acc = np.full(n, np.inf)                 # admittance's |Δ̈| cap (finite on rate-limited drives)
        self._yield_now = self._yield_speed
        self._jerk = None              # stop_jerk at the pose the stop began from
        self.reference = np.zeros((3, n))
        self._t = 0.0
        self.gravity_only = self.brake = self.done = False
        self._holding = False

    def begin(self, q: np.ndarray, v: np.ndarray, tau_c: np.ndarray) -> None:
        """Start the reaction at the flag, from the measured pose q, the estimated velocity v and the disturbance
        τ̂_c."""
        self._stop_from(q, v)
        self._holding = False
        self.gravity_only = self.kind in ("stop0", "float")
        self.brake = self.kind == "stop0"
        self.done = self.kind == "stop0"
        if self.kind == "admittance" and self.stop_jerk is not None and self.stiffness is not None \
                and self.damping is not None:   # what the feedback can follow within the drives' rate, here
            self._yield_now = np.minimum(self._yield_speed, RETRACT_RATE_SHARE * self._jerk / self.stiffness)
            self._yield_acc = RETRACT_RATE_SHARE * self._jerk / self.damping
        if self.kind == "retract":
            norm = float(np.linalg.norm(tau_c))
            if norm > 0:
                self._S[2] = tau_c / norm
                self._trapezoid(self._S[2])

    def _trapezoid(self, d: np.ndarray) -> None:
        """Retract's s(t): distance, top speed and acceleration with no joint beyond its deceleration and
        velocity limits."""
        p, P = self.p, self._P
        a = np.abs(d)
        moving = a > 0
        acc = float(np.min(p.stop_decel[moving] / a[moving]))
        vtop = float(min(p.retract_speed, np.min(self.v_max[moving] / a[moving])))
        dist = p.retract_distance
        if P[6] > 0.0:                 # drives that limit the torque rate: s = dist (10x³ − 15x⁴ + 6x⁵), x = t/T_r,
            # with its peak speed 1.875 dist/T_r, acceleration 5.77 dist/T_r² and starting jerk 60 dist/T_r³ within them
            jerk = float(np.min(self._jerk[moving] / a[moving]))
            if self.stiffness is not None:     # the feedback's own slew, M_ii k_i |d_i| ṡ, at most half the rate R_i
                vtop = min(vtop, float(np.min(RETRACT_RATE_SHARE * self._jerk[moving]
                                              / (self.stiffness[moving] * a[moving]))))
            T_r = max(1.875 * dist / vtop, np.sqrt(5.774 * dist / acc), (60.0 * dist / jerk) ** (1.0 / 3.0))
            P[1:6] = dist, vtop, acc, 0.5 * T_r, 0.0
            return
        if dist < vtop ** 2 / acc:                      # a triangle: never at the top speed
            vtop = float(np.sqrt(dist * acc))
        ta = vtop / acc
        P[1:6] = dist, vtop, acc, ta, dist / vtop - ta

    def hold(self, q: np.ndarray, v: np.ndarray) -> None:
        """Stop where the arm is now, and hold there under control (float and admittance once the push has ended,
        with ``resume = "acknowledge"``)."""
        self._stop_from(q, v)
        self._holding = True
        self.gravity_only = self.brake = False

    def _stop_from(self, q: np.ndarray, v: np.ndarray) -> None:
        """A controlled stop from (q, v) and nothing else (no retract, no admittance offset): T = max_i |v_i|/a_i."""
        S, P = self._S, self._P
        S[0], S[1], S[2:5] = q, v, 0.0
        P[:] = 0.0
        P[0] = max(float(np.max(np.abs(v) / self.p.stop_decel)), self.dt)      # every joint stops at the same time
        if self.stop_jerk is not None and self.kind != "stop1":   # a stop held under control after it: smooth,
            P[6] = 1.0                     # peak q̈ 1.5 |q̇₀|/T, starting jerk 6 |q̇₀|/T², within the drives' rates
            self._jerk = self.stop_jerk(q)
            P[0] = max(1.5 * P[0], float(np.max(np.sqrt(6.0 * np.abs(v) / self._jerk))), self.dt)
        self._t = 0.0

    def step(self, tau_c: np.ndarray, strong: bool) -> np.ndarray:
        """This period's reference (rows q, q̇, q̈), with :attr:`gravity_only`, :attr:`brake` and :attr:`done` updated.

        Args:
            tau_c: The disturbance the reaction acts on, τ̂_c.
            strong: Whether a flag is up.
        """
        self._t += self.dt
        t, T = self._t, self._P[0]
        kind = self.kind
        if kind == "admittance" and not self._holding:
            top = _kernels.admittance_step(tau_c if strong else self._no_push, self._S, self.dt, self.p.tau_s,
                                           self._yield_now, self._yield_acc)
            self.done = not strong and t >= T and top < self.p.v_zero
        elif kind == "float" and not self._holding:
            self.done = not strong
        elif kind == "stop1":                      # the controlled stop's reference at rest: torque off, brakes on
            self.gravity_only = self.brake = self.done = self.done or t >= T
        elif kind != "stop0":                      # stop2, retract, and a hold after float or admittance
            self.done = t >= max(T, 2 * self._P[4] + self._P[5])
        _kernels.safety_reference(self._S, self._P, t, self.reference)
        return self.reference
