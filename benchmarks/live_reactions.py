"""Every reaction on a franka-sim FR3 sweeping into a wall, through libfranka's wire protocol, at two speeds.

    python benchmarks/live_reactions.py VENV_PYTHON               # franka-sim's interpreter; writes the JSON
    python benchmarks/live_reactions.py VENV_PYTHON --write-docs  # and puts its table into docs/reactions.md

The arm starts at franka-sim's home pose and turns joint 1 by 0.6 rad (a quintic, in 6 s or 3 s, then held 2 s) into a
box 0.3 m to its side; its forearm meets it at about 0.26 rad. The MJCF differs from the model: joint friction and
damping the model lacks, and twice the rotor inertia the model's sidecar guesses. Static thresholds 3 N m (joints
1-4) and 1 N m (5-7). Each row: the launcher's ground truth (peak normal force, time above 140 N, impulse, over the
whole run), and from the drive's recording the flag's latency after the contact's onset (the robot's clock), the
flange's speed over the 10 ms before the onset, the time from the flag until every joint is slower than 0.01 rad/s
for 20 ms, and the flange's largest displacement from where it was at the flag. Stop categories 0 and 1 end the session (the arm's
own controller holds it) and their runs record no rest. Strategy 2 takes the obstacle's side from the contact
isolated from τ̂_d (``nsmo drive``'s default on a live arm). Admittance yields within what the feedback can follow at
the drives' rate (nsmo.control.safety). Wall-clock paced: each row takes about 13 s.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from _results import write_json, write_sections  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "live_reactions.json"
DOC = ROOT / "docs" / "reactions.md"
LAUNCHER = ROOT / "nsmo" / "live" / "franka_sim_server.py"
HOME = np.array([0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785])
ARMATURE = [0.1, 0.1, 0.08, 0.08, 0.03, 0.03, 0.02]
SCENE = {"joints": {"frictionloss": [0.4] * 4 + [0.2] * 3, "damping": [0.3, 0.3, 0.2, 0.2, 0.05, 0.05, 0.05],
                    "armature": ARMATURE},
         "obstacles": [{"name": "wall", "pos": [0.5, 0.3, 0.65], "size": [0.2, 0.02, 0.2]}]}
THRESHOLDS = "[protection]\ntau_s = [3.0, 3.0, 3.0, 3.0, 1.0, 1.0, 1.0]\n"
REACTIONS = ("0", "1", "2", "stop0", "stop1", "stop2", "retract", "float", "admittance")
DURATIONS, TURN, HOLD = (6.0, 3.0), 0.6, 2.0


def sweep_csv(path: Path, duration: float) -> Path:
    """Joint 1 from HOME by TURN rad in ``duration`` s (10x³ − 15x⁴ + 6x⁵: at rest at both ends), then HOLD s."""
    t = np.arange(0.0, duration + HOLD + 1e-9, 1e-3)
    x = np.clip(t / duration, 0.0, 1.0)
    q = np.tile(HOME, (t.size, 1))
    q[:, 0] += TURN * (10 * x**3 - 15 * x**4 + 6 * x**5)
    rows = "\n".join(",".join(f"{v:.6f}" for v in (ti, *qi)) for ti, qi in zip(t, q))
    path.write_text("t," + ",".join(f"q.joint{i}" for i in range(1, 8)) + "\n" + rows + "\n")
    return path


def _serve(python: str, tmp: Path, host: str) -> subprocess.Popen:
    (tmp / "scene.json").write_text(json.dumps(SCENE))
    log = tmp / "sim.log"
    proc = subprocess.Popen([python, str(LAUNCHER), "--host", host, "--config", str(tmp / "scene.json"), "--truth",
                             str(tmp / "truth.jsonl")], stdout=open(log, "w"), stderr=subprocess.STDOUT,
                            start_new_session=True)
    deadline = time.monotonic() + 90
    while "Server running in background thread" not in log.read_text():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise SystemExit(f"franka-sim did not start: {log.read_text()[-2000:]}")
        time.sleep(0.2)
    time.sleep(0.3)
    return proc


def figures(robot, drive_dir: Path, events: list) -> dict:
    """One row's figures (module docstring) from a drive's folder and the launcher's truth."""
    import pinocchio as pin

    d = np.load(drive_dir / "drive.npz")
    t_abs = (d["t"] + float(d["t_start"])) * 1e3                       # the robot's clock, ms = physics steps
    contacts = [e for e in events if e["kind"] == "contact"]
    onset = next(e for e in contacts if e["event"] == "onset")
    ends = [e for e in contacts if e["event"] in ("end", "open")]
    flagged = np.flatnonzero((t_abs >= onset["step"] - 0.5) & d["flags"].any(axis=1))
    f = int(flagged[0]) if flagged.size else None
    frame = robot.model.getFrameId("link8")

    def flange(q):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        return robot.data.oMf[frame].translation.copy()

    k = int(np.searchsorted(t_abs, onset["step"]))
    speed = float(np.linalg.norm(flange(d["q"][max(k - 1, 0)]) - flange(d["q"][max(k - 11, 0)])) / 10e-3)  # before
    rest = dist = None
    if f is not None:
        still = np.all(np.abs(d["dq"][f:]) < 0.01, axis=1)
        run = np.convolve(still, np.ones(20, dtype=int), "valid") == 20
        if run.any():
            rest = float(d["t"][f + int(np.argmax(run))] - d["t"][f])
        p0 = flange(d["q"][f])
        dist = max(float(np.linalg.norm(flange(q) - p0)) for q in d["q"][f::10])
    return {"flange_speed_m_s": round(speed, 3),
            "peak_force_N": round(max(e["peak"] for e in ends), 1),
            "above_limit_s": round(sum(e["above_limit_s"] for e in ends), 3),
            "impulse_Ns": round(sum(e["impulse_Ns"] for e in ends), 2),
            "flag_ms": None if f is None else round(float(t_abs[f] - onset["step"]), 1),
            "rest_after_flag_s": None if rest is None else round(rest, 3),
            "stop_distance_m": None if dist is None else round(dist, 4)}


def run(python: str, urdf: Path, duration: float, reaction: str, host: str) -> dict:
    """One row: a fresh server, one drive along the sweep with ``reaction``, the truth read after the server stops."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sweep, thr, out = sweep_csv(tmp / "sweep.csv", duration), tmp / "thr.toml", tmp / "drive"
        thr.write_text(THRESHOLDS)
        proc = _serve(python, tmp, host)
        try:
            t0 = time.monotonic()
            r = subprocess.run([sys.executable, "-m", "nsmo.cli", "drive", f"franka://{host}?latency=2", "--robot",
                                str(urdf), "--arm-gravity", str(urdf), "--trajectory", str(sweep), "--thresholds",
                                str(thr), "--strategy", reaction, "--out", str(out), "--quiet", "--no-html"],
                               capture_output=True, text=True)
            if r.returncode not in (0, 1) or not (out / "metrics.json").is_file():
                raise SystemExit(f"nsmo drive --strategy {reaction}: {r.stderr[-2000:]}")
            time.sleep(max(0.0, duration + HOLD + 0.5 - (time.monotonic() - t0)))   # the same span of contact
        finally:
            proc.terminate()
            proc.wait(timeout=30)
        events = [json.loads(line) for line in (tmp / "truth.jsonl").read_text().splitlines() if line.strip()]
        import nsmo

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
            robot = nsmo.load_robot(urdf)
        m = json.loads((out / "metrics.json").read_text())
        return {"robot": "fr3 (franka-sim)", "event": "clamp", "sweep_s": duration, "reaction": reaction,
                **figures(robot, out, events), "stop_reason": m["stop_reason"]}


def table(rows: list) -> str:
    """Peak force / time to rest after the flag / flange's stopping distance, per sweep and reaction."""
    head = ("Peak contact force (N) / time to rest after the flag (ms) / the flange's stopping distance (mm); "
            "**bold**: above 140 N; -: not at rest (or the session ended, stop0 and stop1: the arm's own controller "
            "holds it).\n\n| sweep | flange m/s | flag ms | " + " | ".join(_name(r) for r in REACTIONS) + " |\n|"
            + "---|" * (3 + len(REACTIONS)))
    lines = [head]
    for dur in DURATIONS:
        cells = {r["reaction"]: r for r in rows if r["sweep_s"] == dur}
        first = cells[REACTIONS[0]]

        def cell(r):
            force = f"**{r['peak_force_N']:.0f}**" if r["peak_force_N"] > 140 else f"{r['peak_force_N']:.0f}"
            rest = "-" if r["rest_after_flag_s"] is None else f"{r['rest_after_flag_s'] * 1e3:.0f}"
            dist = "-" if r["stop_distance_m"] is None else f"{r['stop_distance_m'] * 1e3:.0f}"
            return f"{force} / {rest} / {dist}"

        lines.append(f"| {dur:g} s | {first['flange_speed_m_s']:.2f} | {first['flag_ms']:.0f} | "
                     + " | ".join(cell(cells[r]) for r in REACTIONS) + " |")
    return "\n".join(lines)


def _name(reaction: str) -> str:
    return {"0": "none", "1": "Strategy 1", "2": "Strategy 2 (isolated)"}.get(reaction, reaction)


def main() -> int:
    if len(sys.argv) < 2 or sys.argv[1].startswith("-"):
        raise SystemExit(__doc__)
    python = sys.argv[1]
    from nsmo.report.folder import versions

    urdf_src = subprocess.run([python, "-c", "from franka_sim import FrankaSimServer as S; print(S.DEFAULT_ARM_URDF)"],
                              capture_output=True, text=True, check=True).stdout.strip()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        urdf = Path(tmp) / "fr3.urdf"
        urdf.write_text(Path(urdf_src).read_text())
        urdf.with_suffix(".toml").write_text(f"armature = {[a / 2 for a in ARMATURE]}\n")   # a guess: half
        total = len(DURATIONS) * len(REACTIONS)
        for dur in DURATIONS:
            for reaction in REACTIONS:
                rows.append(run(python, urdf, dur, reaction, f"127.0.0.{90 + len(rows) % 20}"))
                print(f"\r{len(rows)}/{total} runs ", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    write_json(RESULTS, {"rows": rows, "versions": versions(),
                         "command": "python benchmarks/live_reactions.py VENV_PYTHON --write-docs"})
    text = table(rows)
    print(text)
    if "--write-docs" in sys.argv:
        write_sections(DOC, {"reactions:fr3": text})
    return 0


if __name__ == "__main__":
    sys.exit(main())
