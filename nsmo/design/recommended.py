r"""The recommended designs for any robot: :func:`design_observer`, :func:`design_controller`, and :func:`design_report`.

They need no control theory from the caller; each choice is explained in the docstrings and
measured in docs/reproduction.md.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .._checks import scalar_or_vector
from ..errors import DesignError, InputError
from .descriptor import descriptor_form, state_space
from .gains import ControllerGains, ObserverGains, controller_injection_gain
from .lipschitz import lipschitz_constant
from .lmi import appendix1_lmi, certify_gamma
from .placement import observer_poles, place_controller, place_observer

__all__ = ["LAYER_GAIN_RATIO", "RATE_CAP", "RATE_LIMIT", "design_controller", "design_observer", "design_report"]

#: Largest ω·dt the recommended observer chooses by itself.
RATE_CAP = 0.5
#: Largest ω·dt accepted for an explicit bandwidth.
RATE_LIMIT = 1.0
#: β: the boundary layer's linear gain Φρ/ε is at most β ω³ (the observer's own gain from q̂ − q to f̂_d).
LAYER_GAIN_RATIO = 0.5


def design_observer(robot, dt: float, *, bandwidth: float | None = None, phi_ratio: float = 0.002,
                    f_M: float = 20.0, f_m: float = 100.0, zeta: float = 0.1, switching: str = "sat",
                    boundary_layer: float | None = None, substeps: int = 1,
                    encoder_resolution: float | None = None, noise_std: float = 0.0) -> ObserverGains:
    r"""A recommended sliding mode observer for any robot, needing no control theory from the caller.

    The design (docs/reproduction.md has the measurements behind each choice):

    * **Φ = φ I small**, φ = ``phi_ratio`` · ω. The descriptor model (11) makes f_d a
      first-order process of rate Φ, so the linear part of the observer recovers the
      fraction :math:`1 - \phi L_2'/\omega^3 \approx 1 - 3\phi/\omega` of a constant
      disturbance (99.4 % here). With the paper's Φ = 36 I and L̄ it recovers 0.14 %
      and leaves everything to the switching term.
    * **Poles at −ω** (triple, per joint) by :func:`place_observer`: no overshoot on a
      disturbance step; half of a step is reached after ≈ 2.67/ω. Quantization noise of
      step Δ reaches f̂_d with a gain ~ω³, so ω is set by the encoder: 110 rad/s at
      2¹⁶ counts/rev (on the paper arm: half of a pulse reached in 22 ms, quiet τ̂_d noise
      0.025 N m, by ``benchmarks/observer_accuracy.py``),
      scaled by (Δ/Δ₁₆)^(−0.4) for other encoders and clipped to [60, 400] rad/s; and by the
      sample rate: at most ω·dt = 0.5 (:data:`RATE_CAP`), so a 100 Hz log gets ω = 50 rad/s
      (half of a pulse in 50 ms on the paper arm; ``benchmarks/low_rate.py``). The observer is
      discretized exactly, so a larger ω·dt stays stable (measured up to 3), but beyond the
      cap the estimate is mostly quantization noise and model error amplified; an explicit
      ``bandwidth`` is refused above ω·dt = 1 (:data:`RATE_LIMIT`).
    * **The switching term of eq. (14)** with its gain from the disturbance bounds,
      :math:`\rho = f_M + \max|\lambda(\Phi^{-1})| f_m + \zeta` (large, since Φ is small:
      Φρ ≈ f_m is the rate at which it may move f̂_d), through a boundary layer
      (``"sat"``) on s = q̂ − q (H = I): inside the layer it is a linear gain Φρ/ε on the
      position error, outside it restores like sgn. It shortens the detection latency and
      removes part of the remaining steady-state bias. The half-width is
      ε = max(4Δ, Φρ / (β ω³)) with β = 0.5 (:data:`LAYER_GAIN_RATIO`): the layer's gain is at most
      half the observer's own gain ω³ from position error to f̂_d. At 1 kHz with a 2¹⁶
      encoder the first term wins (ε = 4Δ, as before); at low rates, where ω is small, the
      second does. Without it the switching term's gain f_m/4Δ ≈ 2.6·10⁵ dwarfs ω³
      (1.25·10⁵ at ω = 50, 2.7·10⁴ at ω = 30) and, on a plant whose model is off (rotor
      inertia and friction missing), τ̂_d rings by ±20 N m at ω = 30 (2.5 N m with the sized
      layer; ``benchmarks/low_rate.py``).

    Args:
        robot: The robot (its n is used).
        dt: Control period, s.
        bandwidth: ω in rad/s (default: from the encoder resolution and the rate, see above;
            the gains record it and how it was chosen in ``bandwidth`` and ``note``).
        phi_ratio: φ/ω.
        f_M, f_m, zeta: Bounds of eq. (7) on |f_d| (rad/s²) and |ḟ_d| (rad/s³), and ζ of eq. (14).
        switching, boundary_layer, substeps: See :class:`ObserverGains`.
        encoder_resolution: Δ, rad per count (default: 2π / ``robot.encoder_counts``, the sidecar's
            ``encoder_counts``, else 2¹⁶ counts per revolution).
        noise_std: Standard deviation of any other position noise, rad. The design uses the
            effective step max(Δ, √12 σ): the step whose quantization noise has that σ.

    Raises:
        DesignError: an explicit ω with ω·dt > 1 (the sample rate cannot carry it), or a bad bound.
    """
    n = robot.n
    if not dt > 0:
        raise InputError("dt", f"expected a positive control period, got {dt!r}")
    if encoder_resolution is None:
        encoder_resolution = 2 * np.pi / (getattr(robot, "encoder_counts", None) or 2**16)
    if not encoder_resolution > 0:
        raise InputError("encoder_resolution", f"expected a positive step in rad, got {encoder_resolution!r}")
    if not np.isfinite(noise_std) or noise_std < 0:
        raise InputError("noise_std", f"expected a non-negative noise level in rad, got {noise_std!r}")
    encoder_resolution = max(float(encoder_resolution), np.sqrt(12.0) * float(noise_std))
    if bandwidth is None:
        w_enc = float(np.clip(110.0 * (encoder_resolution / (2 * np.pi / 2**16)) ** -0.4, 60.0, 400.0))
        w = min(w_enc, RATE_CAP / dt)
        note = (f"from the encoder ({w_enc:.4g} rad/s)" if w == w_enc else
                f"capped by the rate: omega*dt = {RATE_CAP:g} (the encoder alone would allow {w_enc:.4g} rad/s)")
    else:
        w = float(bandwidth)
        note = "given"
        if not w > 0 or w * dt > RATE_LIMIT:
            raise DesignError(f"observer bandwidth {w:g} rad/s is not in (0, {RATE_LIMIT:g}/dt = {RATE_LIMIT / dt:g}] "
                              f"for dt = {dt:g} s; leave it unset to get the largest the rate carries "
                              f"({min(RATE_CAP / dt, 400.0):g} rad/s or less)")
    for name, val in (("f_M", f_M), ("f_m", f_m), ("zeta", zeta), ("phi_ratio", phi_ratio)):
        if not np.isfinite(val) or val < 0 or (name == "phi_ratio" and val == 0):
            raise InputError(name, f"expected a finite {'positive' if name == 'phi_ratio' else 'non-negative'} number, got {val!r}")
    phi = phi_ratio * w
    desc = descriptor_form(n, phi)
    L = place_observer(desc, [-w, -w, -w])
    rho = np.full(n, f_M + f_m / phi + zeta)                     # eq. (14)
    if boundary_layer is None:
        eps = max(4 * encoder_resolution, phi * float(rho.max()) / (LAYER_GAIN_RATIO * w**3))
    else:
        eps = float(boundary_layer)
    return ObserverGains(desc.Phi, L, np.eye(n), rho, switching, eps, substeps, f"recommended(w={w:g})",
                         bandwidth=w, note=note).validate(n)


def design_controller(robot, observer: ObserverGains, *, poles: Sequence[float] = (-20.0, -40.0),
                      rho: float | Sequence[float] = 0.5, switching: str = "sat",
                      boundary_layer: float = 0.05, injection: str = "none") -> ControllerGains:
    r"""A recommended sliding mode controller (eqs. 24–30) for any robot.

    K by :func:`place_controller` (real poles, default −20 and −40 rad/s per joint,
    well below the observer's), G = I, and a switching term of magnitude ``rho``
    (rad/s²) with a boundary layer on ŝ (``boundary_layer`` in rad/s), so the torque
    does not chatter. ``rho`` replaces eq. (30)'s bound, which with realistic f_M, f_m
    is a torque larger than any protection threshold.
    """
    n = robot.n
    observer.validate(n)
    K = place_controller(n, poles)
    r = scalar_or_vector(rho, n, "rho")
    return ControllerGains(K=K, G=np.eye(2 * n), L1=controller_injection_gain(observer, injection), rho=r,
                           switching=switching, boundary_layer=boundary_layer, name="recommended").validate(n)


def design_report(robot, observer: ObserverGains, controller: ControllerGains, *, lipschitz_samples: int = 1000,
                  lmi: bool = True) -> dict:
    """Everything ``nsmo design`` prints: gains, eigenvalues, the Appendix I LMI, γ certified and estimated.

    Returns a JSON-serializable dict (complex eigenvalues as [re, im] pairs).
    """
    n = robot.n
    desc = descriptor_form(n, observer.Phi, require_positive=False)
    poles = observer_poles(desc, observer.L)
    A, _, _ = state_space(n)
    hurwitz = bool(np.max(poles.real) < 0)
    out = {
        "robot": robot.name,
        "n": n,
        "observer": {
            "name": observer.name,
            "Phi": observer.Phi.tolist(),
            "L": observer.L.tolist(),
            "H": observer.H.tolist(),
            "rho": np.asarray(observer.rho).tolist(),
            "switching": observer.switching,
            "boundary_layer": observer.boundary_layer,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in poles],
            "hurwitz": hurwitz,
        },
        "controller": {
            "name": controller.name,
            "K": controller.K.tolist(),
            "rho": np.asarray(controller.rho).tolist(),
            "switching": controller.switching,
            "eigenvalues_A_plus_K": [[float(z.real), float(z.imag)] for z in np.linalg.eigvals(A + controller.K)],
        },
    }
    est = lipschitz_constant(robot, samples=lipschitz_samples)
    out["lipschitz"] = {"gamma_estimate": est.gamma, "samples": est.samples, "at_q": est.q.tolist(),
                        "at_v": est.v.tolist(), "at_u": est.u.tolist()}
    if hurwitz:
        out["theorem1"] = {"gamma_certified": certify_gamma(desc, observer.L)}
        out["theorem1"]["holds_for_estimate"] = bool(out["theorem1"]["gamma_certified"] > est.gamma)
        if lmi:
            r = appendix1_lmi(desc, observer.L)
            out["appendix1_lmi"] = {"eta": r.eta, "H": r.H.tolist(), "residual": r.residual,
                                    "relative_residual": r.relative_residual, "p33_min": r.p33_min,
                                    "status": r.status}
    return out
