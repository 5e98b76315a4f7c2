"""Observer accuracy: the paper's gains (each switching function) against the recommended design.

    python benchmarks/observer_accuracy.py [--json benchmarks/results/observer_accuracy.json] [--quick]

The arm is driven by known torques (a computed-torque PD law on the true state;
the observer is not in the loop) while a known disturbance acts: quiet, then a
constant torque held for 4 s, quiet, then a 100 ms pulse. The observer sees
joint encoders quantized to 2^16 counts per revolution. Reported per
observer (worst joint):

* steady-state error of τ̂_d on the constant disturbance, % of its size (mean over its last 2 s);
* standard deviation of τ̂_d while no disturbance acts, N m;
* RMS velocity error, rad/s;
* time from the pulse's onset until |τ̂_d| on the pulsed joint first reaches half the pulse, ms;
* the largest |τ̂_d| while quiet (if it exceeds half the pulse, the latency is meaningless).

Targets for the recommended design (issue 3): ≤ 2 %, ≤ 0.03 N m, ≤ 30 ms, ≤ 0.02 rad/s.
Deterministic: the same numbers on every machine.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

import nsmo
from nsmo.design import ObserverGains, design_observer
from nsmo.estimation.observer import SlidingModeObserver
from nsmo.sim import drive_open_loop

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import write_json  # noqa: E402

DT = 1e-3
T_CONST = (2.0, 6.0)
T_PULSE = (8.0, 8.1)
DURATION = 10.0
PAPER_LAYER = 5e-5   # boundary layer for the paper's gains: the widest that keeps its switching term restoring


def scenario(robot_name: str):
    """Disturbance, reference, pulsed joint and pulse size for a robot."""
    robot = nsmo.load_robot(robot_name)
    n = robot.n
    if robot_name == "paper_2dof":
        const = np.array([1.5, -1.0])
        pulse_joint, pulse = 0, 2.0
        A, W, q0 = np.array([0.8, 1.5]), np.array([np.pi / 5, np.pi / 4]), np.zeros(2)
    else:
        const = np.zeros(n)
        const[1], const[3 if n > 3 else 2] = 5.0, -3.0
        pulse_joint, pulse = 1, 8.0
        q0 = np.clip(np.array([0.0, -0.6, 0.3, -1.9, 0.2, 1.5, 0.5][:n]), robot.q_min + 0.2, robot.q_max - 0.2)
        A, W = 0.25 * np.ones(n), np.linspace(0.6, 1.2, n)

    def disturbance(t):
        d = np.zeros(n)
        if T_CONST[0] <= t < T_CONST[1]:
            d += const
        if T_PULSE[0] <= t < T_PULSE[1]:
            d[pulse_joint] += pulse
        return d

    def reference(t):
        return q0 + A * np.sin(W * t), A * W * np.cos(W * t)

    return robot, disturbance, reference, const, pulse_joint, pulse


def evaluate(robot_name: str, gains: ObserverGains, counts: float = 2**16, noise_std: float = 0.0) -> dict:
    robot, disturbance, reference, const, pj, pulse = scenario(robot_name)
    obs = SlidingModeObserver(robot, gains, DT)
    L = drive_open_loop(robot, obs, disturbance, DURATION, reference=reference, counts_per_rev=counts,
                        noise_std=noise_std)
    t, dh = L["t"], L["dh"]
    loaded = np.abs(const) > 0
    steady = (t >= T_CONST[1] - 2.0) & (t < T_CONST[1])
    sse = np.abs(dh[steady].mean(0) - const)[loaded] / np.abs(const[loaded]) * 100
    quiet = ((t > 0.5) & (t < T_CONST[0])) | ((t > T_CONST[1] + 0.5) & (t < T_PULSE[0])) | (t > T_PULSE[1] + 0.5)
    on = int(np.searchsorted(t, T_PULSE[0]))
    hit = np.nonzero(np.abs(dh[on:, pj]) >= 0.5 * pulse)[0]
    return {
        "robot": robot_name,
        "observer": gains.name,
        "steady_state_error_pct": float(sse.max()),
        "quiet_std_Nm": float(dh[quiet].std(0).max()),
        "quiet_peak_Nm": float(np.abs(dh[quiet]).max()),
        "velocity_rms": float(np.sqrt(((L["vh"] - L["v"])[t > 0.5] ** 2).mean(0)).max()),
        "half_pulse_latency_ms": float(hit[0] * DT * 1e3) if len(hit) else None,
        "half_pulse_Nm": 0.5 * pulse,
    }


def cases(quick: bool):
    paper = nsmo.load_robot("paper_2dof")
    out = [
        ("paper_2dof", ObserverGains.paper()),
        ("paper_2dof", ObserverGains.paper(switching="sat", boundary_layer=PAPER_LAYER)),
        ("paper_2dof", ObserverGains.paper(switching="tanh", boundary_layer=PAPER_LAYER)),
        ("paper_2dof", design_observer(paper, DT)),
        ("paper_2dof", replace(design_observer(paper, DT), rho=np.zeros(2), name="recommended, switching off (rho=0)")),
    ]
    if not quick:
        for name in ("ur5", "panda"):
            robot = nsmo.load_robot(name)
            out += [(name, ObserverGains.paper(robot.n)), (name, design_observer(robot, DT))]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/observer_accuracy.json"))
    ap.add_argument("--quick", action="store_true", help="paper arm only")
    args = ap.parse_args(argv)
    rows = []
    for robot_name, gains in cases(args.quick):
        r = evaluate(robot_name, gains)
        rows.append(r)
        lat = "-" if r["half_pulse_latency_ms"] is None else f"{r['half_pulse_latency_ms']:.0f}"
        flag = "  (quiet noise above half pulse)" if r["quiet_peak_Nm"] >= r["half_pulse_Nm"] else ""
        print(f"{r['robot']:10s} {r['observer']:36s} sse {r['steady_state_error_pct']:7.2f} %  "
              f"quiet std {r['quiet_std_Nm']:7.4f} N m  v rms {r['velocity_rms']:7.4f} rad/s  "
              f"half-pulse {lat:>4s} ms{flag}", flush=True)
    write_json(args.json, {"dt": DT, "counts_per_rev": 2**16, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
