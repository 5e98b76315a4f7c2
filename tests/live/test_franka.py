"""nsmo drive on a franka-sim FR3 through libfranka's wire protocol (pylibfranka): the loop holds the arm while
scripted pushes act, flags them within 30 ms on the robot's clock, and refuses bad input before the arm moves."""

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import nsmo
from nsmo.live.franka import FR3_TORQUE_LIMIT

from _shared import run_nsmo

#: The arm's pose when franka-sim starts (its ARM_INITIAL_Q).
HOME = [0.0, 0.0, 0.0, -1.57, 0.0, 1.57, 0.785]


def _flag_latency_ms(drive_dir, onset_step: int) -> float:
    """Robot-clock ms from a push's onset to the first flag after it (the launcher numbers each state by the physics
    step it was taken at, so the robot's clock in ms is the physics step)."""
    d = np.load(drive_dir / "drive.npz")
    t_abs = (d["t"] + float(d["t_start"])) * 1e3
    after = np.flatnonzero((t_abs >= onset_step - 0.5) & d["flags"].any(axis=1))
    return float(t_abs[after[0]] - onset_step) if after.size else np.inf


def test_hold_flags_every_push_within_30_ms_and_nothing_else(franka_server, fr3_urdf, tmp_path):
    """Two pushes on the forearm (link5) of 20 N and 30 N, 0.4 s each, while the arm holds its pose; the MJCF has
    joint friction and armature the URDF lacks. Static thresholds of 3 N m (joints 1-4) and 1 N m (5-7)."""
    scene = {"joints": {"frictionloss": [0.4] * 4 + [0.2] * 3, "armature": [0.05] * 4 + [0.02] * 3},
             "pushes": [{"body": "link5", "start": 1.5, "duration": 0.4, "force": [0, 20, 0]},
                        {"body": "link5", "start": 3.0, "duration": 0.4, "force": [0, -30, 0]}]}
    server = franka_server(scene)
    thr = tmp_path / "thr.toml"
    thr.write_text("[protection]\ntau_s = [3.0, 3.0, 3.0, 3.0, 1.0, 1.0, 1.0]\n")
    out = tmp_path / "hold"
    proc = run_nsmo("drive", server.address, "--robot", fr3_urdf, "--arm-gravity", fr3_urdf, "--out", out, "--hold",
                    "--duration", 4.5,
                    "--thresholds", thr, "--strategy", 0, "--quiet", "--no-html")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    m = json.loads((out / "metrics.json").read_text())
    pushes = [e for e in server.events() if e["kind"] == "push" and e["event"] == "onset"]
    assert len(pushes) == 2
    for push in pushes:
        peak = max(abs(x) for x in push["tau"])
        assert 2.0 <= peak / 3.0 <= 4.0                      # each push is 2-4 times the thresholds
        assert _flag_latency_ms(out, push["step"]) <= 30.0
    flagged = m["flagged_intervals"]
    starts = sorted({round(r["start"], 1) for r in flagged})
    assert all(any(abs(s - p["t"]) < 0.1 for p in pushes) for s in starts), flagged   # no flag but at the pushes
    assert max(m["tracking_rms"]) < 0.01
    assert m["command_success_rate"]["mean"] >= 0.9
    assert m["periods"]["median_s"] == pytest.approx(1e-3)


def test_bad_input_is_a_named_error_before_the_arm_moves(franka_server, fr3_urdf, tmp_path):
    """An unreachable address, a trajectory 0.1 rad from the arm, a URDF whose joints are not the arm's, thresholds
    for another robot and a duration of 0: each exit status 2 with one line, nothing written, the arm unmoved."""
    server = franka_server({})
    far = tmp_path / "far.csv"
    rows = [[t, *(np.array(HOME) + np.array([0.1, 0, 0, 0, 0, 0, 0]))] for t in (0.0, 1.0)]
    far.write_text("t," + ",".join(f"q.joint{i}" for i in range(1, 8)) + "\n"
                   + "\n".join(",".join(f"{x:.6f}" for x in r) for r in rows) + "\n")
    two = tmp_path / "two.toml"
    two.write_text("[protection]\ntau_s = [1.0, 2.0]\n")
    out = tmp_path / "out"
    cases = [(["franka://127.0.0.254", "--robot", fr3_urdf, "--hold", "--duration", 1], "cannot connect"),
             ([server.address, "--robot", fr3_urdf, "--arm-gravity", fr3_urdf, "--trajectory", far],
              "joint 'joint1' is at"),
             ([server.address, "--robot", "paper_2dof", "--hold", "--duration", 1], "key 'joints'"),
             ([server.address, "--robot", fr3_urdf, "--hold", "--duration", 1, "--thresholds", two], "tau_s"),
             ([server.address, "--robot", fr3_urdf, "--hold", "--duration", 0], "key 'duration'")]
    for args, match in cases:
        proc = run_nsmo("drive", *args, "--out", out, "--quiet", timeout=120)
        assert proc.returncode == 2, (args, proc.stderr)
        assert match in proc.stderr and "Traceback" not in proc.stderr, (args, proc.stderr)
        assert not out.exists()
    # the arm did not move: a fresh connection reads it at its home pose
    import pylibfranka

    q = np.array(pylibfranka.Robot(server.host, pylibfranka.RealtimeConfig.kIgnore).read_once().q)
    np.testing.assert_allclose(q, HOME, atol=1e-3)


_WEIGHTS = """
import json, sys
import mujoco, numpy as np
sys.path.insert(0, sys.argv[1])
from franka_sim_server import ScriptedSim, build_mjcf
from pathlib import Path
sim = ScriptedSim(build_mjcf(json.loads(sys.argv[2]), Path(sys.argv[3])), json.loads(sys.argv[2]), None)
sim.initialize_simulation()
m, d = sim.model, sim.data
d.qpos[:7] = [0.3, -0.5, 0.2, -2.0, 0.4, 1.8, 0.5]
mujoco.mj_inverse(m, d)                           # at rest: the torque that holds the arm against what gravcomp leaves
body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload")
jac = np.zeros((3, m.nv))
if body >= 0:
    mujoco.mj_jacBodyCom(m, d, jac, None, body)
print(json.dumps({"hold": d.qfrc_inverse[:7].tolist(), "payload": (-jac[:, :7].T @ (m.body_mass[body] * m.opt.gravity)).tolist() if body >= 0 else None}))
"""


def test_the_simulated_arm_carries_its_links_weight_and_not_the_payloads(franka_python, tmp_path):
    """The launcher's FR3 compensates its own links' weight and leaves the payload's (the bring-up's load the arm was
    not told about): the torque that holds it at rest is the payload's weight, J_cᵀ m g, and nothing of link7's.
    (MuJoCo's URDF import fused the payload into link7, and the gravcomp meant for the payload then went to the last
    body, link7: 2.8 N m RMS of link7's weight on joint 2 over a recorded motion, in no rigid-body model.)"""
    launcher = Path(nsmo.live.__file__).parent
    scene = {"payload": {"mass": 1.0, "com": [0.0, 0.0, 0.05]}}
    out = subprocess.run([str(franka_python), "-c", _WEIGHTS, str(launcher), json.dumps(scene), str(tmp_path / "a.xml")],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["payload"] is not None
    np.testing.assert_allclose(res["hold"], res["payload"], atol=1e-9)
    assert abs(res["payload"][1]) > 1.0                                          # the load's weight on joint 2


def test_the_bring_up_through_the_wire(franka_server, fr3_urdf, tmp_path):
    """On an FR3 whose MJCF has joint friction, damping and rotor inertia the URDF lacks and a 1 kg load on the
    flange the arm was not told about (its weight not compensated): `nsmo excite` -> `nsmo drive --trajectory`
    (recorded) -> `nsmo identify --coulomb-velocity auto` (checked on a second recorded motion; and with
    `--stick-lead auto`, the friction law the observers cannot use, for the prediction) -> `nsmo calibrate`
    on a contact-free recording -> `nsmo drive --hold` with the identified model and the thresholds while the forearm
    is pushed (flags only: Strategy 1's default bounds, δ = 5 N m on every joint, do not hold this arm; see
    docs/live.md) -> 60 s of contact-free motion and holding with them, not one flag.

    The first drive uses the URDF with a rough guess of the rotor inertia (half the truth), as a user would."""
    scene = {"joints": {"frictionloss": [0.5, 0.5, 0.4, 0.4, 0.2, 0.2, 0.15], "damping": [0.3, 0.3, 0.2, 0.2, 0.05, 0.05, 0.05],
                        "armature": [0.1, 0.1, 0.08, 0.08, 0.03, 0.03, 0.02]},
             "payload": {"mass": 1.0, "com": [0.0, 0.0, 0.05]}}
    guess = tmp_path / "fr3.urdf"
    guess.write_text(fr3_urdf.read_text())
    guess.with_suffix(".toml").write_text("armature = [0.05, 0.05, 0.04, 0.04, 0.015, 0.015, 0.01]\n")
    home = ",".join(str(x) for x in HOME)
    for seed, duration, name in ((0, 20, "excite.csv"), (1, 10, "other.csv")):
        proc = run_nsmo("excite", guess, "--duration", duration, "--pose", home, "--max-excursion", 0.6, "--seed",
                        seed, "--iterations", 40, "--out", tmp_path / name)
        assert proc.returncode == 0, proc.stderr
    recorded = {}
    server = franka_server(scene)
    for name in ("excite", "other"):
        out = tmp_path / f"drive-{name}"
        proc = run_nsmo("drive", server.drive_address, "--robot", guess, "--arm-gravity", fr3_urdf, "--trajectory",
                        tmp_path / f"{name}.csv", "--out", out, "--strategy", 0, "--quiet", "--no-html")
        assert proc.returncode == 0, proc.stderr + proc.stdout
        recorded[name] = json.loads((out / "metrics.json").read_text())
    m = recorded["excite"]
    assert max(m["tracking_rms"]) <= 0.01, m["tracking_rms"]
    assert m["command_success_rate"]["mean"] >= 0.9
    proc = run_nsmo("identify", tmp_path / "drive-excite" / "log.csv", "--robot", guess, "--validate",
                    tmp_path / "drive-other" / "log.csv", "--max-gap", 20, "--coulomb-velocity", "auto",
                    "--out", tmp_path / "id")
    assert proc.returncode == 0, proc.stderr
    report = json.loads((tmp_path / "id" / "report.json").read_text())
    nominal, ident = np.array(report["validation"]["rms_nominal"]), np.array(report["validation"]["rms_identified"])
    assert report["physically_consistent"]
    assert np.all((ident / nominal)[:6] <= 0.10), ident / nominal          # the 10 %, joints 1-6
    assert ident[6] <= 0.4 * nominal[6], ident / nominal                      # joint 7: docs/live.md
    alone = np.array(report["validation"]["ratio_robot_model"])               # without the offsets: what observers use
    assert np.all(alone[:6] <= 0.10) and alone[6] <= 0.4, alone
    # the stick-slip law (Karnopp's; MuJoCo's frictionloss has its form) predicts joint 7 too: the 10 % on
    # every joint, with the lead of MuJoCo's default solref, 1/105 s, to the grid's 2.5 ms (docs/live.md)
    proc = run_nsmo("identify", tmp_path / "drive-excite" / "log.csv", "--robot", guess, "--validate",
                    tmp_path / "drive-other" / "log.csv", "--max-gap", 20, "--coulomb-velocity", "auto",
                    "--stick-lead", "auto", "--no-offsets", "--out", tmp_path / "id-stick")
    assert proc.returncode == 0, proc.stderr
    stick = json.loads((tmp_path / "id-stick" / "report.json").read_text())
    assert np.all(np.array(stick["validation"]["ratio"]) <= 0.10), stick["validation"]["ratio"]
    assert stick["friction"]["stick_lead"] == [0.01] * 7, stick["friction"]
    with warnings.catch_warnings():                                             # its meshes are not beside it
        warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
        vc = nsmo.load_robot(str(tmp_path / "id" / report["files"]["urdf"])).coulomb_velocity
    assert np.all(vc[:6] < 0.01), vc                                            # sharper than the default 0.01 rad/s
    model = tmp_path / "id" / report["files"]["urdf"]
    proc = run_nsmo("calibrate", tmp_path / "drive-other" / "log.csv", "--robot", model, "--max-gap", 20, "--static",
                    "--out", tmp_path / "thr.toml")
    assert proc.returncode == 0, proc.stderr
    server.stop()
    pushes = [{"body": "link5", "start": 2.0, "duration": 0.4, "force": [0, 25, 0]},
              {"body": "link6", "start": 4.0, "duration": 0.4, "force": [0, 0, 15]}]
    server = franka_server({**scene, "pushes": pushes})
    out = tmp_path / "drive-hold"
    proc = run_nsmo("drive", server.drive_address, "--robot", model, "--arm-gravity", fr3_urdf, "--hold", "--duration", 6,
                    "--thresholds",
                    tmp_path / "thr.toml", "--strategy", 0, "--out", out, "--quiet", "--no-html")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    hold = json.loads((out / "metrics.json").read_text())
    onsets = [e for e in server.events() if e["kind"] == "push" and e["event"] == "onset"]
    assert len(onsets) == 2
    for push in onsets:
        assert _flag_latency_ms(out, push["step"]) <= 30.0, push
    for r in hold["flagged_intervals"]:           # nothing flagged but the pushes and the return after them
        assert any(p["start"] - 0.05 <= r["start"] <= p["start"] + p["duration"] + 0.3 for p in pushes), r
    assert max(hold["tracking_rms"]) < 0.01
    # 60 s with nothing touching the arm, with the identified model and the thresholds (the observer they were
    # calibrated with, from their [calibrated] record): both trajectories (20 s, and the 10 s one calibrated on) and
    # 30 s of holding, flags only: not one flag (three runs of three here). With the default Coulomb smoothing,
    # 0-0.7 s flagged while moving, where a joint slid slowly (docs/live.md).
    server.stop()
    server = franka_server(scene)
    quiet = []
    for k, what in enumerate((["--trajectory", tmp_path / "excite.csv"], ["--trajectory", tmp_path / "other.csv"],
                              ["--hold", "--duration", 30])):
        out = tmp_path / f"quiet-{k}"
        proc = run_nsmo("drive", server.drive_address, "--robot", model, "--arm-gravity", fr3_urdf, *what,
                        "--thresholds", tmp_path / "thr.toml", "--strategy", 0, "--out", out, "--quiet", "--no-html",
                        timeout=180)
        assert proc.returncode == 0, proc.stderr + proc.stdout
        quiet.append(json.loads((out / "metrics.json").read_text()))
        assert json.loads((out / "gains.json").read_text())["observer"]["bandwidth"] == pytest.approx(110.0)
    flagged = [r for m in quiet for r in m["flagged_intervals"]]
    assert flagged == [], flagged
    assert sum(m["duration_s"] for m in quiet) >= 60.0


def test_stop_category_0_ends_the_session_at_the_push(franka_server, fr3_urdf, tmp_path):
    """A 30 N push on the forearm at 1.5 s while the arm holds under stop0: the loop asks for the brakes within
    30 ms of the onset, which on libfranka ends the session (motion_finished: the arm's own controller holds it);
    nothing before the push."""
    from nsmo.live.loop import BRAKE_REASON

    scene = {"joints": {"frictionloss": [0.4] * 4 + [0.2] * 3, "armature": [0.05] * 4 + [0.02] * 3},
             "pushes": [{"body": "link5", "start": 1.5, "duration": 0.4, "force": [0, 30, 0]}]}
    server = franka_server(scene)
    thr = tmp_path / "thr.toml"
    thr.write_text("[protection]\ntau_s = [3.0, 3.0, 3.0, 3.0, 1.0, 1.0, 1.0]\n")
    out = tmp_path / "stop0"
    proc = run_nsmo("drive", server.address, "--robot", fr3_urdf, "--arm-gravity", fr3_urdf, "--out", out, "--hold",
                    "--duration", 3.0, "--thresholds", thr, "--strategy", "stop0", "--quiet", "--no-html")
    assert proc.returncode == 1, proc.stderr + proc.stdout          # the session ended before the target did
    m = json.loads((out / "metrics.json").read_text())
    assert m["stop_reason"].startswith(BRAKE_REASON), m["stop_reason"]
    onset = next(e for e in server.events() if e["kind"] == "push" and e["event"] == "onset")
    d = np.load(out / "drive.npz")
    end_ms = (float(d["t"][-1]) + float(d["t_start"])) * 1e3
    assert 0.0 <= end_ms - onset["step"] <= 30.0, (end_ms, onset["step"])


def test_one_arm_drives_twice_in_one_process(franka_server, fr3_urdf):
    """The arm's stop closes its connection: a second drive of the same FrankaArm in the same process connects and
    runs (libfranka's robot serves one client; with the first connection kept open the second connect waits for
    ever, and the subprocess's timeout fails the test)."""
    server = franka_server()
    code = f"""
import warnings
import nsmo
from nsmo.live import drive, open_arm
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    robot = nsmo.load_robot({str(fr3_urdf)!r})
arm = open_arm({server.address!r}, gravity_model=robot)
for _ in range(2):
    log = drive(arm, robot, duration=0.5, protection=nsmo.ProtectionParams(n=7, strategy=0, tau_s=3.0))
    print(log.stop_reason, len(log.t))
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    runs = [line.rsplit(" ", 1) for line in proc.stdout.splitlines()]
    assert [r[0] for r in runs] == ["end of the target"] * 2, proc.stdout
    assert all(int(r[1]) >= 400 for r in runs), proc.stdout


def _wall_case():
    """The wall case of ``benchmarks/live_reactions.py`` (its scene, sweep and thresholds): the test re-runs three of
    that benchmark's reactions on the very case its table reports."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
    try:
        import live_reactions
    finally:
        sys.path.pop(0)
    return live_reactions


def test_an_obstacle_is_flagged_and_the_reactions_halve_its_force(franka_server, fr3_urdf, tmp_path):
    """The arm turns joint 1 into a wall 0.3 m to its side (its forearm meets it at about 0.26 rad); the MJCF has
    friction and damping the model lacks and twice the rotor inertia the model guesses. With flags only the
    controller keeps pressing (the clamp's force grows to the torque limits); with stop2 the arm stops and holds
    where it met the wall, with retract it backs off and holds clear of it, and admittance gives way within what the
    drives' torque rate lets the feedback follow (it diverged before that cap). The contact's onset is flagged
    within 30 ms (the robot's clock), and each reaction's peak force is at most half of that without one: what is
    left is the impact, before any flag."""
    case = _wall_case()
    scene = case.SCENE
    guess = tmp_path / "fr3.urdf"
    guess.write_text(fr3_urdf.read_text())
    guess.with_suffix(".toml").write_text(f"armature = {[a / 2 for a in case.ARMATURE]}\n")   # half the truth
    sweep = case.sweep_csv(tmp_path / "sweep.csv", 6.0)
    thr = tmp_path / "thr.toml"
    thr.write_text(case.THRESHOLDS)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
        model = nsmo.load_robot(fr3_urdf)                   # the gravity the arm adds (--arm-gravity)
    runs = {}
    for strategy in ("0", "stop2", "retract", "admittance"):
        server = franka_server(scene)
        out = tmp_path / f"wall-{strategy}"
        proc = run_nsmo("drive", server.drive_address, "--robot", guess, "--arm-gravity", fr3_urdf, "--trajectory",
                        sweep, "--thresholds", thr, "--strategy", strategy, "--out", out, "--quiet", "--no-html")
        assert proc.returncode == 0, proc.stderr + proc.stdout
        server.stop()                                   # the truth's open contact episodes are written at the stop
        contacts = [e for e in server.events() if e["kind"] == "contact"]
        onset = next(e for e in contacts if e["event"] == "onset")
        assert 2.5 < onset["t"] < 3.1, onset               # where the forearm meets the wall
        assert _flag_latency_ms(out, onset["step"]) <= 30.0
        runs[strategy] = contacts
        d = np.load(out / "drive.npz")      # what was sent: within the FR3's torque limits and its 1000 N m/s
        sent = d["tau"][2:] - np.array([model.gravity(q) for q in d["q"][:-2]])   # row k acted from write k - 2
        assert np.all(np.abs(sent) <= FR3_TORQUE_LIMIT + 1e-9)
        assert np.all(np.abs(np.diff(sent, axis=0)) <= 1.0 * d["periods"][1:-2, None] + 1e-9)
    peak = {s: max(e["peak"] for e in c if e["event"] in ("end", "open")) for s, c in runs.items()}
    assert peak["0"] > 140.0, peak                       # pressed: above ISO/TS 15066's 140 N for the hand
    assert all(peak[s] <= 0.5 * peak["0"] for s in ("stop2", "retract", "admittance")), peak
    ends = [e for e in runs["retract"] if e["event"] == "end"]
    assert len([e for e in runs["retract"] if e["event"] == "onset"]) == 1 and ends, runs["retract"]
    assert ends[0]["t"] - ends[0]["onset"] < 0.3            # backed off within 300 ms, and never touched again
