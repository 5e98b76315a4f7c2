"""The recommended observer at any sample rate, on an exact model and on a plant the model lacks.

    python benchmarks/low_rate.py [--json benchmarks/results/low_rate.json]
    python benchmarks/low_rate.py --markdown       # the table of docs/benchmarks.md, from that JSON

Deterministic. For every rate from 50 Hz to 2 kHz, ``design_observer(robot, dt)`` with no
bandwidth given (it picks ω = min(encoder choice, 0.5/dt)), run as in
``benchmarks/observer_accuracy.py`` (the arm driven by known torques, a disturbance held
for 4 s then a 100 ms pulse, 2^16-count encoders):

* **paper arm, exact model**: steady-state error of τ̂_d on the held disturbance (%), quiet-time
  standard deviation (N m), time to half of the pulse (ms);
* **UR5 whose plant has what its URDF lacks** (rotor inertia 0.1–0.5 kg m², Coulomb friction
  1–3 N m, viscous 0.3–2 N m s/rad): τ̂_d against the *whole* disturbance the model sees
  (the pulse plus the missing dynamics, τ_model(q, q̇, q̈) − τ_plant(q, q̇, q̈)) while no pulse
  acts: largest and RMS error (N m), with today's boundary layer and with the old one (ε = 4Δ),
  whose switching gain f_m/ε is far above ω³ at low rates and makes τ̂_d ring.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

import nsmo
from nsmo.design import design_observer
from nsmo.estimation import SlidingModeObserver
from nsmo.sim import drive_open_loop

sys.path.insert(0, str(Path(__file__).resolve().parent))
import observer_accuracy as oa  # noqa: E402  (the same disturbance and reference)
from _results import write_json  # noqa: E402

RATES = (50, 100, 125, 250, 500, 1000, 2000)
COUNTS = 2**16
UR5_PLANT = dict(armature=[0.5, 0.5, 0.3, 0.1, 0.1, 0.1], coulomb=[3.0, 3.0, 2.0, 1.0, 1.0, 1.0],
                 viscous=[2.0, 2.0, 1.0, 0.3, 0.3, 0.3])


def evaluate(robot_name: str, dt: float, gains, plant_robot=None) -> dict:
    """Accuracy of τ̂_d against the whole disturbance the observer's model sees (external + model error)."""
    robot, dist, ref, const, pj, pulse = oa.scenario(robot_name)
    truth = plant_robot or robot
    obs = SlidingModeObserver(robot, gains, dt)
    L = drive_open_loop(truth, obs, dist, oa.DURATION, reference=ref, counts_per_rev=COUNTS,
                        substeps=max(2, int(round(dt / 5e-4))))
    t, dh = L["t"], L["dh"]
    # the torque the model lacks at the true state, τ_model(q, q̇, q̈) − τ_plant(q, q̇, q̈), with the
    # plant's own q̈ at the sample (u + d held over the period)
    missing = np.zeros_like(L["d"])
    if plant_robot is not None:
        for k, (q, v, u, d) in enumerate(zip(L["q"], L["v"], L["u"], L["d"])):
            a = truth.forward_dynamics(q, v, u + d)
            missing[k] = robot.inverse_dynamics(q, v, a) - (u + d)
    td = L["d"] + missing
    loaded = np.abs(const) > 0
    steady = (t >= oa.T_CONST[1] - 2.0) & (t < oa.T_CONST[1])
    sse = np.abs(dh[steady].mean(0) - td[steady].mean(0))[loaded] / np.abs(const[loaded]) * 100
    quiet = ((t > 0.5) & (t < oa.T_CONST[0])) | ((t > oa.T_CONST[1] + 0.5) & (t < oa.T_PULSE[0])) | (t > oa.T_PULSE[1] + 0.5)
    on = int(np.searchsorted(t, oa.T_PULSE[0]))
    hit = np.nonzero(np.abs(dh[on:, pj] - td[on - 1, pj]) >= 0.5 * pulse)[0]
    err = (dh - td)[quiet]
    return {"robot": robot_name, "rate_hz": round(1 / dt), "observer": gains.name, "bandwidth": gains.bandwidth,
            "boundary_layer": gains.boundary_layer, "steady_state_error_pct": float(sse.max()),
            "quiet_std_Nm": float(dh[quiet].std(0).max()), "quiet_err_max_Nm": float(np.abs(err).max()),
            "quiet_err_rms_Nm": float(np.sqrt((err ** 2).mean(0)).max()),
            "half_pulse_latency_ms": float(hit[0] * dt * 1e3) if len(hit) else None}


def markdown(rows) -> str:
    """The docs table: one line per rate."""
    out = ["| rate | ω (rad/s) | paper arm: τ̂_d error held (%) | quiet std (N m) | half-pulse (ms) "
           "| UR5, model error: max / RMS error (N m) | same, old 4-count layer |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    by = {}
    for r in rows:
        by.setdefault(r["rate_hz"], []).append(r)
    for rate, (p, m, old) in sorted(by.items()):
        lat = "-" if p["half_pulse_latency_ms"] is None else f"{p['half_pulse_latency_ms']:.0f}"
        out.append(f"| {rate} Hz | {m['bandwidth']:.3g} | {p['steady_state_error_pct']:.2f} | {p['quiet_std_Nm']:.4f} | {lat} "
                   f"| {m['quiet_err_max_Nm']:.2f} / {m['quiet_err_rms_Nm']:.3f} "
                   f"| {old['quiet_err_max_Nm']:.2f} / {old['quiet_err_rms_Nm']:.3f} |")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/low_rate.json"))
    ap.add_argument("--markdown", action="store_true", help="print the Markdown table from --json and exit")
    args = ap.parse_args(argv)
    if args.markdown:
        print(markdown(json.loads(args.json.read_text())["rows"]))
        return 0
    paper, ur5 = nsmo.load_robot("paper_2dof"), nsmo.load_robot("ur5")
    plant = nsmo.load_robot("ur5", **UR5_PLANT)
    rows = []
    print(f"{'rate Hz':>7s} {'omega':>6s} | paper arm, exact model: {'sse %':>6s} {'quiet std':>9s} {'half-pulse ms':>13s} "
          f"| UR5 plant with model error: {'err max':>7s} {'err rms':>7s} | same, old layer 4 counts: {'err max':>7s} {'err rms':>7s}")
    for rate in RATES:
        dt = 1.0 / rate
        g_paper = design_observer(paper, dt)
        p = evaluate("paper_2dof", dt, g_paper)
        g = design_observer(ur5, dt)
        m = evaluate("ur5", dt, g, plant)
        old = evaluate("ur5", dt, replace(g, boundary_layer=4 * 2 * np.pi / COUNTS, name=g.name + "/old layer"), plant)
        rows += [p, m, old]
        lat = "-" if p["half_pulse_latency_ms"] is None else f"{p['half_pulse_latency_ms']:.0f}"
        print(f"{rate:7d} {g.bandwidth:6.0f} | {'':23s} {p['steady_state_error_pct']:6.2f} {p['quiet_std_Nm']:9.4f} "
              f"{lat:>13s} | {'':27s} {m['quiet_err_max_Nm']:7.2f} {m['quiet_err_rms_Nm']:7.3f} | {'':25s} "
              f"{old['quiet_err_max_Nm']:7.2f} {old['quiet_err_rms_Nm']:7.3f}", flush=True)
    write_json(args.json, {"counts_per_rev": COUNTS, "ur5_plant": UR5_PLANT, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
