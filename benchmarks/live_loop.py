"""The live loop's own cost per period, against the Pinocchio calls it makes, and a 60 s run on a franka-sim FR3.

    python benchmarks/live_loop.py                       # nsmo's simulated arms (no extra dependency)
    python benchmarks/live_loop.py --franka VENV_PYTHON  # also 60 s on a franka-sim FR3 (franka-sim's interpreter)

Wall-clock, so machine-dependent: the loop's time per period (from the state's arrival to the command's send:
the cycle, the torque limits, the recording) is given as a ratio to the Pinocchio calls of one period (ABA + CRBA
of the observer, RNEA of the controller; and G(q) for an arm that carries its weight), timed in the same process.
On sim:// the arm's own integration is outside that window. Target (issue 21): the ratio ≤ 5. On the franka-sim
run the window also holds pylibfranka's ``writeOnce`` (packing and sending the command datagram). Results in
benchmarks/results/live_loop.json, with the machine.
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import write_json  # noqa: E402

import nsmo  # noqa: E402
from nsmo.live import SimulatedArm, drive  # noqa: E402
from nsmo.report.drive import drive_metrics  # noqa: E402
from nsmo.sim import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def pinocchio_us(robot, repeats: int = 3000) -> float:
    """The median time of one period's Pinocchio calls (ABA + CRBA + RNEA) on ``robot``, microseconds."""
    m, d = robot.model, robot.model.createData()
    rng = np.random.default_rng(0)
    q, v, a = robot.neutral(), rng.normal(size=robot.n) * 0.1, rng.normal(size=robot.n)
    ts = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        pin.aba(m, d, q, v, a)
        pin.crba(m, d, q)
        pin.rnea(m, d, q, v, a)
        ts[i] = time.perf_counter() - t0
    return float(np.median(ts) * 1e6)


def simulated(scenario: str, robot_name: str, duration: float) -> dict:
    sc = load_scenario(scenario)
    robot = nsmo.load_robot(robot_name)
    arm = SimulatedArm(sc, compensates_gravity=robot.gravity_loaded)
    log = drive(arm, robot, duration=duration, protection=sc.protection.replace(strategy=1))
    m = drive_metrics(log)
    pin_us = pinocchio_us(robot)
    return {"arm": arm.address, "robot": robot.name, "n": robot.n, "duration_s": duration,
            "loop_us_median": m["loop_us"]["median"], "loop_us_p99": m["loop_us"]["p99"], "pinocchio_us": pin_us,
            "ratio": m["loop_us"]["median"] / pin_us}


def franka(python: str, seconds: float) -> dict:
    """60 s holding on a franka-sim FR3 (nsmo's launcher in franka-sim's environment)."""
    host = "127.0.0.77"
    launcher = ROOT / "nsmo" / "live" / "franka_sim_server.py"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        log = open(tmp / "sim.log", "w")
        proc = subprocess.Popen([python, str(launcher), "--host", host, "--truth", str(tmp / "truth.jsonl"),
                                 "--mjcf", str(tmp / "fr3.xml")], stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
        try:
            deadline = time.monotonic() + 90
            while "Server running in background thread" not in (tmp / "sim.log").read_text():
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise SystemExit(f"franka-sim did not start: {(tmp / 'sim.log').read_text()[-2000:]}")
                time.sleep(0.2)
            urdf = subprocess.run([python, "-c", "from franka_sim import FrankaSimServer as S; print(S.DEFAULT_ARM_URDF)"],
                                  capture_output=True, text=True, check=True).stdout.strip()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                robot = nsmo.load_robot(urdf)
            arm = nsmo.live.open_arm(f"franka://{host}", gravity_model=robot)
            out = drive(arm, robot, duration=seconds, protection=nsmo.ProtectionParams(n=7, strategy=0, tau_s=3.0))
        finally:
            proc.terminate()
            proc.wait(timeout=30)
    m = drive_metrics(out)
    pin_us = pinocchio_us(robot)
    return {"arm": "franka-sim FR3 (pylibfranka)", "duration_s": m["duration_s"], "periods": m["periods"],
            "command_success_rate": m["command_success_rate"], "loop_us_median": m["loop_us"]["median"],
            "loop_us_p99": m["loop_us"]["p99"], "pinocchio_us": pin_us, "ratio": m["loop_us"]["median"] / pin_us,
            "stop_reason": m["stop_reason"]}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--franka", metavar="PYTHON", help="franka-sim's interpreter: also run 60 s on its FR3")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "live_loop.json"))
    args = ap.parse_args()
    rows = [simulated("paper-2dof", "paper_2dof", 25.0), simulated("ur5-model-error", "ur5", 18.0)]
    if args.franka:
        rows.append(franka(args.franka, args.seconds))
    for r in rows:
        print(f"{r['arm']:34s} loop {r['loop_us_median']:6.1f} us (p99 {r['loop_us_p99']:6.1f}), Pinocchio calls "
              f"{r['pinocchio_us']:5.2f} us: ratio {r['ratio']:5.2f}")
        if "periods" in r:
            p = r["periods"]
            print(f"  {r['duration_s']:.1f} s: periods median {p['median_s'] * 1e3:.3f} ms, p99 {p['p99_s'] * 1e3:.3f} ms, "
                  f"{p['late_states']} late states, {p['missed_periods']} missed periods; success rate "
                  f"{r['command_success_rate']}")
    write_json(Path(args.out), {"machine": {"processor": platform.processor() or platform.machine(),
                                            "python": platform.python_version(), "system": platform.platform()},
                                "command": "python benchmarks/live_loop.py" + (" --franka PYTHON" if args.franka else ""),
                                "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
