"""Every number quoted in docs/reproduction.md, recomputed.

    python benchmarks/paper_consistency.py [--json benchmarks/results/paper_consistency.json]

Deterministic (runs in about half a minute).
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

import nsmo
from nsmo.control import SlidingModeController
from nsmo.design import (
    ControllerGains,
    ObserverGains,
    appendix1_lmi,
    certify_gamma,
    descriptor_form,
    design_controller,
    design_observer,
    lemma1_gain,
    lipschitz_constant,
    observer_poles,
    theorem1_feasible,
)
from nsmo.estimation.observer import SlidingModeObserver
from nsmo.sim import Plant, quantize

sys.path.insert(0, str(Path(__file__).parent))
from observer_accuracy import evaluate  # noqa: E402

DT = 1e-3


def eig_list(ev):
    ev = ev[np.argsort(ev.real)]
    return [complex(round(z.real, 3), round(z.imag, 3)) for z in ev]


def track(robot, og, cg, duration=4.0):
    """The paper's reference, observer in the loop, 2^16-count encoders."""
    A, W = np.array([1.5, 5.0]), np.array([np.pi / 5, np.pi / 12])
    obs, ctl = SlidingModeObserver(robot, og, DT), SlidingModeController(robot, cg, DT)
    plant = Plant(robot, DT, substeps=4)
    u = np.zeros(2)
    err, us = [], []
    for k in range(int(duration / DT)):
        t = k * DT
        y = quantize(plant.q, 2**16)
        est = obs.update(y, u)
        qd, vd, ad = A * np.sin(W * t), A * W * np.cos(W * t), -A * W**2 * np.sin(W * t)
        u = ctl.update(t, np.r_[qd, vd], np.r_[vd, ad], est, y)
        err.append(qd - plant.q)
        us.append(u)
        plant.step(u)
        if not np.isfinite(plant.q).all() or np.abs(plant.v).max() > 1e3:
            return {"diverged_at_s": round(t, 3)}
    e, u = np.array(err)[1000:], np.array(us)[1000:]
    return {"tracking_max_rad": float(np.abs(e).max()), "u_rms_Nm": np.sqrt((u**2).mean(0)).round(3).tolist(),
            "u_peak_Nm": np.abs(u).max(0).round(2).tolist(),
            "du_rms_Nm": np.sqrt((np.diff(u, axis=0) ** 2).mean(0)).round(4).tolist()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/paper_consistency.json"))
    args = ap.parse_args(argv)
    robot = nsmo.load_robot("paper_2dof")
    out: dict = {}
    g = ObserverGains.paper()
    d_pos = descriptor_form(2, 36.0)
    d_neg = descriptor_form(2, -36.0, require_positive=False)
    out["eig_printed_L_phi_plus36"] = eig_list(observer_poles(d_pos, g.L))
    out["eig_printed_L_phi_minus36"] = eig_list(observer_poles(d_neg, g.L))
    out["lemma1_phi36_kappa36.1"] = lemma1_gain(d_pos, 0.1, relative=True)[[0, 2, 4], 0].round(4).tolist()
    L_neg = lemma1_gain(d_neg, 0.1)
    out["lemma1_phi-36_kappa0.1"] = {"L": L_neg[[0, 2, 4], 0].round(4).tolist(), "eig": eig_list(observer_poles(d_neg, L_neg))}
    try:
        lemma1_gain(d_pos, 0.1)
    except nsmo.DesignError as exc:
        out["lemma1_phi36_kappa0.1"] = str(exc)
    for gamma in (0.0, 5.0):
        r = appendix1_lmi(d_pos, g.L, gamma=gamma)
        out[f"lmi_gamma{gamma:g}"] = {"eta": r.eta, "H": np.diag(r.H).round(6).tolist(), "relative_residual": r.relative_residual,
                                      "p33_min": r.p33_min, "P_norm": float(np.linalg.norm(r.P, 2)), "status": r.status}
    out["gamma_certified_paper"] = certify_gamma(d_pos, g.L)
    out["theorem1_paper_gamma100"] = theorem1_feasible(d_pos, g.L, 100.0)[0]
    rec = design_observer(robot, DT)
    out["gamma_certified_recommended"] = certify_gamma(descriptor_form(2, rec.Phi), rec.L)
    out["lipschitz_paper_arm"] = lipschitz_constant(robot, samples=4000).gamma
    # Linear part alone: fraction of a constant f_d recovered = L3 / (Φ L2) for the paper's gains.
    out["paper_linear_fraction"] = 262.1 / (36.0 * 5241.8)
    out["paper_H_negative_phi_plus36"] = evaluate("paper_2dof", replace(g, H=-g.H, name="paper, H<0, Phi>0"))
    # Controller variants on the paper's reference.
    cp = ControllerGains.paper(g)
    out["ctrl_paper_sign"] = track(robot, g, cp)
    out["ctrl_paper_sat"] = track(robot, g, ControllerGains.paper(g, switching="sat", boundary_layer=0.05))
    out["ctrl_paper_sat_printed_sign30"] = track(robot, g, ControllerGains.paper(g, switching="sat", boundary_layer=0.05,
                                                                                as_printed_sign=True))
    for inj in ("printed", "effective", "none"):
        out[f"ctrl_recommended_injection_{inj}"] = track(robot, rec, design_controller(robot, rec, injection=inj))
    K = cp.K
    out["paper_K_eig_A_plus_K"] = eig_list(np.linalg.eigvals(np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 4))]]) + K))
    out["paper_K_realized_poles"] = [np.sort(np.roots([1.0, -K[2 + i, 2 + i], -K[2 + i, i]]).real).tolist() for i in range(2)]
    out["paper_ctrl_rho_eq30"] = float(cp.rho[0])
    M0 = robot.mass_matrix([0.0, 0.0])
    out["paper_ctrl_switch_torque_Nm"] = (M0 @ np.full(2, cp.rho[0])).round(2).tolist()

    for k, v in out.items():
        print(f"{k}: {v}")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(out, indent=2, default=lambda z: [z.real, z.imag] if isinstance(z, complex) else str(z)))
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
