"""The text of ``nsmo design``: the gains, their eigenvalues, the Lipschitz estimate, Theorem 1 and Appendix I's LMI.

:func:`design_text` formats what :func:`nsmo.design.design_report` computed; nothing is computed here.
"""

from __future__ import annotations

import numpy as np

__all__ = ["design_text"]


def _eig(pairs) -> str:
    return ", ".join(f"{re:.4g}" if abs(im) < 1e-6 * max(1, abs(re)) else f"{re:.4g}{im:+.4g}j" for re, im in pairs)


def _theorem1(t1: dict) -> list[str]:
    covers = t1["holds_for_estimate"]
    lines = [f"  Theorem 1 certified for gamma < {t1['gamma_certified']:.4g} ({'covers' if covers else 'does NOT cover'}"
             " the estimate)"]
    if not covers:
        lines.append("    The theorem is a sufficient condition for the worst pair of states, and the light joints of real "
                     "arms make gamma large;\n    certifying it would take a bandwidth that multiplies the encoder noise by "
                     "omega^3. Nothing to do unless the\n    estimate is poor in simulation (benchmarks/observer_accuracy.py) "
                     "or on your logs (nsmo estimate): docs/reproduction.md section 3.")
    return lines


def design_text(robot, og, rep: dict, dt: float, *, as_json: bool = False) -> str:
    """The lines ``nsmo design`` prints for ``rep`` (:func:`~nsmo.design.design_report` of ``og`` on ``robot``), or
    with ``as_json`` the report itself as JSON."""
    if as_json:
        import json

        return json.dumps(rep, indent=2)
    o, c = rep["observer"], rep["controller"]
    n = robot.n
    L = np.array(o["L"])
    lines = [f"{robot.name} (n = {n}), observer '{o['name']}', controller '{c['name']}', dt = {dt:g} s"]
    if np.isfinite(og.bandwidth):
        lines.append(f"  observer bandwidth omega = {og.bandwidth:.4g} rad/s ({og.note}); omega*dt = {og.bandwidth * dt:.3g}")
    lines.append(f"  Phi = diag{np.diag(np.array(o['Phi'])).round(5).tolist()} 1/s  (descriptor scaling, eq. 11)")
    blocks = [[float(f"{L[k * n + i, i]:.5g}") for k in range(3)] for i in range(min(n, 3))]
    lines.append(f"  L per joint: L1 [1/s], L2 [1/s^2], L3 [1/s^3] = {blocks}" + (" ..." if n > 3 else "")
                 + "  (eq. 12; large because the observer is third order per joint: poles at -omega)")
    lines.append(f"  H (switching surface s = H(q_hat - q), eq. 15, used by the observer) = "
                 f"diag{np.diag(np.array(o['H'])).tolist()}; rho = {np.round(o['rho'], 4).tolist()} rad/s^2 (eq. 14), "
                 f"switching '{o['switching']}', boundary layer {o['boundary_layer']:.3g} rad")
    lines.append(f"  eig E^-1(A - L C) = {_eig(o['eigenvalues'])}  ({'Hurwitz' if o['hurwitz'] else 'NOT Hurwitz'})")
    lip = rep["lipschitz"]
    lines.append(f"  Lipschitz constant of g (estimate, {lip['samples']} samples): {lip['gamma_estimate']:.4g} 1/s^2")
    if "theorem1" in rep:
        lines += _theorem1(rep["theorem1"])
    if "appendix1_lmi" in rep:
        a = rep["appendix1_lmi"]
        lines.append(f"  Appendix I LMI (eqs. 40-42): eta = {a['eta']:.3e}, its own H = "
                     f"diag{np.round(np.diag(np.array(a['H'])), 6).tolist()} (what the LMI solves for, compared with the "
                     f"paper's -0.0115; not the H above), relative residual of (16) {a['relative_residual']:.2e}, "
                     f"min eig P33 {a['p33_min']:.2e} ({a['status']})")
    lines.append(f"  K rows {n + 1}..{2 * n} (the ones reaching u): {np.array(c['K'])[n:].round(3).tolist()}")
    lines.append(f"  eig A + K = {_eig(c['eigenvalues_A_plus_K'])}; controller rho = {np.round(c['rho'], 4).tolist()}")
    return "\n".join(lines)
