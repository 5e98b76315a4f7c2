"""A 30 s `nsmo excite` trajectory tracked through libfranka's wire protocol on a franka-sim FR3 that is not its URDF.

    python benchmarks/live_tracking.py --franka VENV_PYTHON                # franka-sim's interpreter
    python benchmarks/live_tracking.py --franka VENV_PYTHON --write-docs   # and the table into docs/live.md

The live-interface issue's tracking target: tracking RMS ≤ 0.01 rad on every joint, no reflex, libfranka's command
success rate ≥ 0.99 on this machine. The arm is the bring-up test's (`tests/live/test_franka.py`): joint friction,
damping and rotor inertia the URDF lacks and a 1 kg load on the flange the arm was not told about; the model is the
URDF with half the true rotor inertia, as a user would guess it. The commands are a user's:

    nsmo excite fr3.urdf --duration 30 --pose HOME --max-excursion 0.6 --seed 0 --out excite.csv
    nsmo drive franka://HOST?latency=2 --robot fr3.urdf --arm-gravity fr3.urdf --trajectory excite.csv --strategy 0

Wall-clock paced (the simulator runs at the wall clock's pace and the loop shares the machine's two cores with it),
so the success rate and the late states depend on the machine; results in benchmarks/results/live_tracking.json,
with the machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))
from live_loop import finish, franka_server, machine  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "live_tracking.json"
HOME = "0,0,0,-1.57,0,1.57,0.785"
#: The bring-up test's arm: what the MJCF has and the URDF lacks.
SCENE = {"joints": {"frictionloss": [0.5, 0.5, 0.4, 0.4, 0.2, 0.2, 0.15],
                    "damping": [0.3, 0.3, 0.2, 0.2, 0.05, 0.05, 0.05],
                    "armature": [0.1, 0.1, 0.08, 0.08, 0.03, 0.03, 0.02]},
         "payload": {"mass": 1.0, "com": [0.0, 0.0, 0.05]}}
GUESS = "armature = [0.05, 0.05, 0.04, 0.04, 0.015, 0.015, 0.01]\n"
TARGET_RMS, TARGET_SUCCESS = 0.01, 0.99


def _nsmo(*args) -> None:
    nsmo = Path(sys.executable).parent / "nsmo"
    proc = subprocess.run([str(nsmo), *map(str, args)], capture_output=True, text=True, timeout=600)
    if proc.returncode != 0:
        raise SystemExit(f"nsmo {args[0]} failed: {proc.stderr[-2000:]}")


def track(python: str, seconds: float) -> dict:
    """Start the server with :data:`SCENE`, design the excitation, drive the trajectory; the drive's figures."""
    with tempfile.TemporaryDirectory() as tmp, franka_server(python, "127.0.0.78", Path(tmp), config=SCENE) as (
            address, urdf):
        tmp = Path(tmp)
        guess = tmp / "fr3.urdf"
        guess.write_text(Path(urdf).read_text())
        guess.with_suffix(".toml").write_text(GUESS)
        _nsmo("excite", guess, "--duration", seconds, "--pose", HOME, "--max-excursion", 0.6, "--seed", 0,
              "--iterations", 40, "--out", tmp / "excite.csv")
        _nsmo("drive", f"{address}?latency=2", "--robot", guess, "--arm-gravity", urdf, "--trajectory",
              tmp / "excite.csv", "--strategy", 0, "--out", tmp / "drive", "--quiet", "--no-html")
        m = json.loads((tmp / "drive" / "metrics.json").read_text())
    return {"trajectory_s": seconds, "duration_s": m["duration_s"], "stop_reason": m["stop_reason"],
            "tracking_rms": m["tracking_rms"], "command_success_rate": m["command_success_rate"],
            "periods": m["periods"], "flagged_s": m["flagged_s"]}


def table(doc: dict) -> str:
    """docs/live.md's lines of a results JSON: the tracking per joint and the run's success rate and periods."""
    r, m = doc["result"], doc["machine"]
    sr, p = r["command_success_rate"], r["periods"]
    n = len(r["tracking_rms"])
    return "\n".join([
        f"Measured on {m.get('cpu') or m['processor']}, Python {m['python']} (`{doc['command']}`): a "
        f"{r['trajectory_s']:.0f} s excitation, {r['duration_s']:.1f} s on the robot's clock; stopped: "
        f"{r['stop_reason']}.", "",
        "| | " + " | ".join(f"joint {j + 1}" for j in range(n)) + " |", "|---|" + "---|" * n,
        "| tracking RMS, mrad | " + " | ".join(f"{1e3 * x:.1f}" for x in r["tracking_rms"]) + " |", "",
        f"Command success rate {sr['mean']:.3f} on average, lowest {sr['min']:.2f} (libfranka's, over its last 100 "
        f"commands); {p['late_states']} late states ({p['missed_periods']} periods missed). Targets: "
        f"≤ {1e3 * TARGET_RMS:.0f} mrad on every joint, ≥ {TARGET_SUCCESS}."])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--franka", metavar="PYTHON", required=True, help="franka-sim's interpreter")
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--out", default=str(RESULTS))
    ap.add_argument("--write-docs", action="store_true", help="put the table into docs/live.md")
    args = ap.parse_args()
    doc = {"machine": machine(), "command": "python benchmarks/live_tracking.py --franka PYTHON",
           "result": track(args.franka, args.seconds)}
    finish(doc, args.out, table, "live:tracking", args.write_docs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
