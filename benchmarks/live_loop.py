"""The live loop's own cost per period, against the Pinocchio calls it makes, and a 60 s run on a franka-sim FR3.

    python benchmarks/live_loop.py                       # nsmo's simulated arms (no extra dependency)
    python benchmarks/live_loop.py --franka VENV_PYTHON  # also 60 s on a franka-sim FR3 (franka-sim's interpreter)
    python benchmarks/live_loop.py --franka VENV_PYTHON --write-docs   # and the table into docs/live.md

Wall-clock, so machine-dependent: the loop's own time per period (from the state's arrival to the command handed to
the arm: the cycle, the arm's gravity torque, the rate and effort limits) is given as a ratio to the Pinocchio calls
of one period (ABA + CRBA of the observer, RNEA of the controller; and G(q) for an arm that carries its weight),
timed in the same process, over the periods with no flag up (the cycle's quiet path; the median over all periods is
beside it). The calls are timed twice: in a loop paced like the drive's, on the same arm right after it (each
period reads a state, makes the calls, writes zero torque: the calls then meet the caches the wait left, as the
drive's periods do), and back to back (3000 in a row, warm). Target (issue 21): the ratio ≤ 5, to the calls in the
loop. The arm's own calls are outside that window and reported beside it:
its ``write`` (on the franka-sim run pylibfranka's ``writeOnce``, packing and sending the command datagram) and,
on sim://, the plant's integration. The sim:// arms hold a pose for 10 s with their scenario's model as the plant
(a model error would keep a flag up, and the reacting path is another figure: ``nsmo bench``'s *cycle,
reacting*); the Panda again with its states paced to the wall clock (``realtime=1``: the loop waits for each state,
as on a real arm, and starts each period with cold caches). The FR3 runs twice: the server and the loop sharing
the cores, then each on its own (``sched_setaffinity``), as a real-time set-up isolates the loop's core. Results
in benchmarks/results/live_loop.json, with the machine.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

# one BLAS thread: the FR3 run moves this process onto one core mid-run, and a BLAS worker sized for two cores then
# spins against its peer on that core (minutes per matrix call); the loop's matrices are too small for threads anyway
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _results import write_json, write_sections  # noqa: E402

import nsmo  # noqa: E402
from nsmo.live import SimulatedArm, drive  # noqa: E402
from nsmo.report.drive import drive_metrics  # noqa: E402
from nsmo.sim import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def pinocchio_us(robot, gravity: bool, repeats: int = 3000) -> float:
    """The median time of one period's Pinocchio calls (ABA + CRBA + RNEA, and G(q) if ``gravity``) on ``robot``,
    microseconds."""
    m, d = robot.model, robot.model.createData()
    rng = np.random.default_rng(0)
    q, v, a = robot.neutral(), rng.normal(size=robot.n) * 0.1, rng.normal(size=robot.n)
    ts = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        pin.aba(m, d, q, v, a)
        pin.crba(m, d, q)
        pin.rnea(m, d, q, v, a)
        if gravity:
            pin.computeGeneralizedGravity(m, d, q)
        ts[i] = time.perf_counter() - t0
    return float(np.median(ts) * 1e6)


def pinocchio_in_loop_us(arm, robot, seconds: float = 10.0) -> float:
    """The median time of one period's Pinocchio calls (as :func:`pinocchio_us`, at each state's q) made in a loop
    paced like the drive's: the same arm, each period reading its state, making the calls, and writing zero torque
    (the arm holds itself: it compensates its weight, or it is nsmo's plant with nothing pushing), microseconds.
    The drive's periods start with the caches the wait left them, and so do these calls."""
    m, d = robot.model, robot.model.createData()
    rng = np.random.default_rng(0)
    v, a, zero = rng.normal(size=robot.n) * 0.1, rng.normal(size=robot.n), np.zeros(robot.n)
    gravity, clock = bool(arm.compensates_gravity), time.perf_counter
    ts = np.empty(int(round(seconds / arm.dt)))
    arm.connect()
    gc.collect()
    gc.disable()
    try:
        st = arm.begin()
        for k in range(len(ts)):
            t0 = clock()
            pin.aba(m, d, st.q, v, a)
            pin.crba(m, d, st.q)
            pin.rnea(m, d, st.q, v, a)
            if gravity:
                pin.computeGeneralizedGravity(m, d, st.q)
            ts[k] = clock() - t0
            arm.write(zero)
            st = arm.read()
    finally:
        arm.stop()
        gc.enable()
    return float(np.median(ts) * 1e6)


def row(arm: str, robot, log, in_loop_us: float) -> dict:
    """The figures of one drive: the loop's time over the quiet periods (and all), the arm's write, the ratios to the
    Pinocchio calls back to back and in a loop paced like the drive's (``in_loop_us``)."""
    m = drive_metrics(log)
    quiet = ~log.flags.any(axis=1)
    loop_us = log.loop_s * 1e6
    pin_us = pinocchio_us(robot, log.compensates_gravity)
    r = {"arm": arm, "robot": robot.name, "n": robot.n, "duration_s": m["duration_s"],
         "quiet_share": float(quiet.mean()),
         "loop_us_median": float(np.median(loop_us[quiet])), "loop_us_p99": float(np.percentile(loop_us[quiet], 99)),
         "loop_us_median_all": m["loop_us"]["median"], "write_us_median": m["write_us"]["median"],
         "pinocchio_us": pin_us, "ratio": float(np.median(loop_us[quiet])) / pin_us,
         "pinocchio_in_loop_us": in_loop_us, "ratio_in_loop": float(np.median(loop_us[quiet])) / in_loop_us,
         "stop_reason": m["stop_reason"]}
    if not log.address.startswith("sim://"):
        r.update(periods=m["periods"], command_success_rate=m["command_success_rate"])
    return r


def simulated(scenario: str, duration: float, realtime: bool = False) -> dict:
    sc = load_scenario(scenario)
    robot = sc.robot
    address = f"sim://{scenario}" + ("?realtime=1" if realtime else "")

    def arm():
        return SimulatedArm(sc.replace(plant_robot=None, friction=None, events=()),
                            compensates_gravity=robot.gravity_loaded, address=address, realtime=realtime)
    log = drive(arm(), robot, duration=duration, protection=sc.protection.replace(strategy=1))
    return row(address, robot, log, pinocchio_in_loop_us(arm(), robot))


def _pin(cores: set) -> None:
    """Every thread of this process onto ``cores`` (the BLAS library's workers too: one left on the server's core
    would stall every matrix call of the loop's set-up, which waits for it)."""
    for tid in os.listdir("/proc/self/task"):
        os.sched_setaffinity(int(tid), cores)


def _cores() -> tuple[set, set] | None:
    """Two disjoint sets of this process's cores (the server's, the loop's), or None with fewer than two."""
    cores = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    return ({cores[0]}, set(cores[1:])) if len(cores) >= 2 else None


@contextlib.contextmanager
def franka_server(python: str, host: str, tmp: Path, core: set | None = None, config: dict | None = None):
    """nsmo's franka-sim launcher in franka-sim's environment on ``host`` (with the scene ``config``; on the cores
    ``core``), its files in ``tmp``: yields its address and the FR3 URDF it serves, and stops it after."""
    launcher = ROOT / "nsmo" / "live" / "franka_sim_server.py"
    (tmp / "scene.json").write_text(json.dumps(config or {}))
    log = open(tmp / "sim.log", "w")
    proc = subprocess.Popen([python, str(launcher), "--host", host, "--config", str(tmp / "scene.json"), "--truth",
                             str(tmp / "truth.jsonl"), "--mjcf", str(tmp / "fr3.xml")], stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True,
                            preexec_fn=None if core is None else (lambda: os.sched_setaffinity(0, core)))
    try:
        deadline = time.monotonic() + 90
        while "Server running in background thread" not in (tmp / "sim.log").read_text():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise SystemExit(f"franka-sim did not start: {(tmp / 'sim.log').read_text()[-2000:]}")
            time.sleep(0.2)
        time.sleep(0.3)
        urdf = subprocess.run([python, "-c", "from franka_sim import FrankaSimServer as S; print(S.DEFAULT_ARM_URDF)"],
                              capture_output=True, text=True, check=True).stdout.strip()
        yield f"franka://{host}", urdf
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def finish(doc: dict, out: str, table, section: str, write_docs: bool) -> None:
    """Write a results JSON, print its table, and with ``write_docs`` put the table into docs/live.md's section."""
    write_json(Path(out), doc)
    print(table(doc))
    if write_docs:
        write_sections(ROOT / "docs" / "live.md", {section: table(doc)})


def franka(python: str, seconds: float, pinned: bool) -> dict:
    """60 s holding on a franka-sim FR3 (nsmo's launcher in franka-sim's environment); ``pinned``: the server on one
    core and the loop on the others, as a real-time set-up isolates the loop's core."""
    cores = _cores() if pinned else None
    with tempfile.TemporaryDirectory() as tmp, \
            franka_server(python, "127.0.0.77", Path(tmp), None if cores is None else cores[0]) as (address, urdf):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            robot = nsmo.load_robot(urdf)
        arm = nsmo.live.open_arm(address, gravity_model=robot)
        mine = os.sched_getaffinity(0) if cores else None
        try:
            if cores:
                _pin(cores[1])
            out = drive(arm, robot, duration=seconds, protection=nsmo.ProtectionParams(n=7, strategy=0, tau_s=3.0))
            in_loop = pinocchio_in_loop_us(arm, robot)           # the same arm again: connect() reconnects
        finally:
            if mine:
                _pin(mine)
    return row("franka-sim FR3 (pylibfranka)" + (", server and loop on their own cores" if cores else ""), robot,
               out, in_loop)


def table(doc: dict) -> str:
    """docs/live.md's table of a results JSON: per arm, the loop's own time, the Pinocchio calls, their ratio, the
    arm's write, and (on franka-sim) the late states."""
    m = doc["machine"]
    lines = [f"Measured on {m.get('cpu') or m['processor']}, Python {m['python']} (`{doc['command']}`); medians over "
             "the periods with no flag up.", "",
             "| arm | joints | loop µs (99th pct) | Pinocchio µs: in the loop / back to back | ratio to each | "
             "the arm's write µs | late states |",
             "|---|---|---|---|---|---|---|"]
    for r in doc["rows"]:
        late = (f"{r['periods']['late_states']} in {r['duration_s']:.0f} s ({r['periods']['missed_periods']} periods "
                "missed)" if "periods" in r else "-")
        lines.append(f"| {r['arm']} | {r['n']} | {r['loop_us_median']:.1f} ({r['loop_us_p99']:.0f}) | "
                     f"{r['pinocchio_in_loop_us']:.2f} / {r['pinocchio_us']:.2f} | **{r['ratio_in_loop']:.1f}** / "
                     f"{r['ratio']:.1f} | {r['write_us_median']:.1f} | {late} |")
    return "\n".join(lines)


def _cpu() -> str:
    try:
        return next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                    if line.startswith("model name"))
    except (OSError, StopIteration):
        return ""


def machine() -> dict:
    """The machine a wall-clock result was measured on."""
    return {"cpu": _cpu(), "cores": os.cpu_count(), "processor": platform.processor() or platform.machine(),
            "python": platform.python_version(), "system": platform.platform()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--franka", metavar="PYTHON", help="franka-sim's interpreter: also run 60 s on its FR3")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "live_loop.json"))
    ap.add_argument("--write-docs", action="store_true", help="put the table into docs/live.md")
    args = ap.parse_args()
    rows = [simulated(name, 10.0) for name in ("paper-2dof", "generic-rope-ball", "panda-rope-ball")]
    rows.append(simulated("panda-rope-ball", 10.0, realtime=True))
    if args.franka:
        rows += [franka(args.franka, args.seconds, pinned) for pinned in (False, True)]
    for r in rows:
        print(f"{r['arm']:30s} loop {r['loop_us_median']:6.1f} us (p99 {r['loop_us_p99']:6.1f}; all periods "
              f"{r['loop_us_median_all']:6.1f}), Pinocchio calls {r['pinocchio_in_loop_us']:5.2f} us in a paced loop, "
              f"{r['pinocchio_us']:5.2f} us back to back: ratios {r['ratio_in_loop']:5.2f}, {r['ratio']:5.2f}; "
              f"the arm's write {r['write_us_median']:5.1f} us; {r['quiet_share']:.3f} of the periods quiet")
        if "periods" in r:
            p = r["periods"]
            print(f"  {r['duration_s']:.1f} s: periods median {p['median_s'] * 1e3:.3f} ms, p99 {p['p99_s'] * 1e3:.3f} ms, "
                  f"{p['late_states']} late states, {p['missed_periods']} missed periods; success rate "
                  f"{r['command_success_rate']}")
    doc = {"machine": machine(),
           "command": "python benchmarks/live_loop.py" + (" --franka PYTHON" if args.franka else ""), "rows": rows}
    finish(doc, args.out, table, "live:loop", args.write_docs)
    return 0


if __name__ == "__main__":
    sys.exit(main())
