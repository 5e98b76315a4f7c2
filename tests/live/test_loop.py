"""The live loop on nsmo's simulated arm (sim://): late periods integrated, an arm that carries its weight, clean
stops, and bad input refused before the arm moves."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import nsmo
from _shared import run_nsmo
from nsmo.live import SimulatedArm, Target, drive, open_arm
from nsmo.sim import load_scenario


def _sine(robot, q0, duration, dt, amp=0.3, w=2.0):
    t = np.arange(int(round(duration / dt)) + 1) * dt
    s = np.sin(w * t)[:, None] * amp * np.ones(robot.n)
    c = np.cos(w * t)[:, None] * amp * w * np.ones(robot.n)
    return Target(q0 + s, c, -(w**2) * s, "sine")


def _tau_d_error(log, arm) -> float:
    """RMS of τ̂_d against the events' torque (zero here: no events act), after the first second."""
    late = log.t > 1.0
    return float(np.sqrt((log.tau_d_hat[late] ** 2).mean()))


def test_late_periods_are_integrated_not_ignored(paper_arm):
    """Every 5th state arrives a period late (the command held over two). The observer integrates the time that
    passed (k - 1 extra steps on interpolated readings), so its estimate on a contact-free motion stays as quiet as
    with no late state; fed the readings as if one period had passed, it reads each late state as a kick."""
    q0 = load_scenario("paper-2dof").q0
    logs = {}
    for miss in (0, 5):
        sc = load_scenario("paper-2dof").replace(events=())
        arm = SimulatedArm(sc, miss_every=miss)
        logs[miss] = drive(arm, paper_arm, target=_sine(paper_arm, q0, 4.0, sc.dt), duration=4.0,
                           protection=nsmo.ProtectionParams(n=2, strategy=0))
    assert logs[5].periods.max() == 2 and (logs[5].periods == 2).sum() == pytest.approx(len(logs[5].t) / 5, rel=0.02)
    quiet, late = _tau_d_error(logs[0], None), _tau_d_error(logs[5], None)
    assert late < 1.5 * quiet + 0.01, (quiet, late)
    # the same late readings through the observer as if one period had passed: far from quiet
    sc = load_scenario("paper-2dof")
    obs = nsmo.SlidingModeObserver(paper_arm, logs[5].gains, sc.dt)
    naive = [obs.update(q, u).tau_d for q, u in zip(logs[5].q, np.vstack([np.zeros(2), logs[5].tau[:-1]]))]
    naive = np.array(naive)[logs[5].t > 1.0]
    assert np.sqrt((naive**2).mean()) > 2 * late, (quiet, late, np.sqrt((naive**2).mean()))
    assert max(np.sqrt(((logs[5].q - logs[5].q_d) ** 2).mean(axis=0))) < 0.01


def test_an_arm_that_carries_its_weight_is_sent_the_torque_above_gravity(ur5):
    """The simulated UR5 adds G(q) itself (as a Franka does): the loop sends u - G(q) and logs u, so holding still
    takes nearly no torque sent, the log's torque is the whole joint torque, and τ̂_d stays small."""
    sc = load_scenario("ur5-model-error").replace(events=(), plant_robot=None)   # only the gravity handling is tested
    arm = SimulatedArm(sc, compensates_gravity=True)
    log = drive(arm, ur5, duration=1.5, protection=nsmo.ProtectionParams(n=6, strategy=0))
    g = np.array([ur5.gravity(q) for q in log.q])
    np.testing.assert_allclose(log.tau[-1], g[-1], atol=0.05)           # what acted: the gravity torque ...
    assert np.abs(log.tau - g)[log.t > 0.5].max() < 0.05                 # ... of which the loop sent ~nothing
    assert np.abs(g).max() > 5.0                                          # (and gravity is not small there)
    assert np.abs(log.tau_d_hat[log.t > 0.5]).max() < 0.2
    assert max(np.sqrt(((log.q - log.q_d) ** 2).mean(axis=0))) < 1e-3


def test_a_push_while_holding_is_flagged_and_bounded(paper_arm):
    """paper-2dof's ball hits link 2 at 5 s while the loop holds the arm (Strategy 1): flagged within 30 ms of the
    contact, and no flag before it."""
    sc = load_scenario("paper-2dof")
    arm = SimulatedArm(sc)
    log = drive(arm, paper_arm, duration=6.0, protection=sc.protection.replace(strategy=1))
    truth_t = np.array([t for t, _ in arm.truth])
    truth = np.array([tau for _, tau in arm.truth])
    onset = truth_t[np.argmax(np.abs(truth).max(axis=1) > 0.05)]
    flagged = log.t[log.flags.any(axis=1)]
    assert flagged.size and 0 <= flagged[0] - onset <= 0.030, (onset, flagged[:3])
    assert (log.mode == 1).any()                                          # the reaction acted


def test_bad_input_is_refused_before_the_arm_moves(paper_arm, ur5, tmp_path):
    sc = load_scenario("paper-2dof")
    arm = SimulatedArm(sc)
    with pytest.raises(nsmo.ConfigError, match=r"sim://paper-2dof: key 'joints'.*the joints of the model 'ur5'"):
        drive(arm, ur5, duration=1.0)
    for bad in (0, -1, float("nan"), 1e9):
        with pytest.raises(nsmo.ConfigError, match="key 'duration'"):
            drive(arm, paper_arm, duration=bad)
    far = Target.hold(sc.q0 + np.array([0.1, 0.0]))
    with pytest.raises(nsmo.ConfigError, match=r"joint 'joint1' is at .*0\.1000 away"):
        drive(arm, paper_arm, target=far, duration=1.0)
    outside = Target.hold(sc.q0)
    outside.q[0, 1] = paper_arm.q_max[1] + 0.01
    with pytest.raises(nsmo.ConfigError, match="within joint 'joint2''s limits"):
        drive(arm, paper_arm, target=Target(np.vstack([sc.q0, outside.q]), np.zeros((2, 2)), np.zeros((2, 2)), "t"),
              duration=1.0)
    for address in ("ftp://x", "sim://", "franka:/x", "sim://paper-2dof?miss_every=1", "sim://paper-2dof?speed=2"):
        with pytest.raises(nsmo.NsmoError, match=r"address|option|miss_every"):
            open_arm(address)
    with pytest.raises(nsmo.UnknownNameError):
        open_arm("sim://no-such-scenario")
    out = tmp_path / "x"
    for args, match in ((["--hold"], "--hold needs --duration"), (["--hold", "--duration", "0"], "key 'duration'"),
                        (["--hold", "--duration", "1", "--poles", "-40"], "--poles -40: expected two")):
        proc = run_nsmo("drive", "sim://paper-2dof", "--robot", "paper_2dof", "--out", out, *args)
        assert proc.returncode == 2 and match in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
        assert not out.exists()


def test_sigterm_stops_cleanly_and_the_recording_is_readable(tmp_path):
    """SIGTERM in the middle of a 60 s drive: exit status 130, the folder written whole, its log.csv read back by
    `nsmo estimate`."""
    out = tmp_path / "drv"
    proc = subprocess.Popen([sys.executable, "-m", "nsmo.cli", "drive", "sim://paper-2dof?realtime=1", "--robot",
                             "paper_2dof", "--out", str(out), "--hold", "--duration", "60", "--no-html"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(8.0)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["stop_reason"] == "signal SIGTERM" and 1.0 < m["duration_s"] < 60.0
    est = run_nsmo("estimate", out / "log.csv", "--robot", "paper_2dof", "--out", tmp_path / "est", "--no-html")
    assert est.returncode == 0, est.stderr
    assert f"{m['states']} samples at 1000 Hz" in est.stdout


def test_a_sensor_that_sticks_stops_the_loop(paper_arm):
    """Joint 2's encoder jumps 0.5 rad and stays there (a loose encoder): the observer's gate rejects it, the loop
    stops as a sensor fault, and no torque beyond the arm's limits was ever sent."""

    class Glitch(SimulatedArm):
        def read(self):
            st = super().read()
            if st.t > 1.0:
                st.q[1] += 0.5
            return st

    sc = load_scenario("paper-2dof").replace(events=())
    arm = Glitch(sc)
    log = drive(arm, paper_arm, duration=5.0, protection=sc.protection.replace(strategy=1))
    assert log.stop_reason.startswith("sensor fault on joint 'joint2'")
    assert 1.0 < log.t[-1] < 1.1
    assert np.all(np.abs(log.tau) <= arm.torque_limit + 1e-9)
    assert not log.flags.any()


def test_a_load_the_arm_does_not_know_shows_in_tau_d_hat(ur5):
    """ur5-model-error's plant is 10 % heavier than its URDF and carries a 1 kg tool; the simulated arm adds the
    *URDF's* gravity, as a Franka adds its own model's. Held still, τ̂_d is what that compensation misses,
    G_model(q) - G_plant(q) (to 1 % and 0.02 N m); with the sign of the arm's gravity flipped in the loop, or the
    arm's gravity left out of what acted, it would not be."""
    sc = load_scenario("ur5-model-error").replace(events=())
    arm = SimulatedArm(sc, compensates_gravity=True)
    log = drive(arm, ur5, duration=3.0, protection=nsmo.ProtectionParams(n=6, strategy=0))
    q = log.q[-1]
    missed = ur5.gravity(q) - sc.true_robot.gravity(q)
    assert np.abs(missed).max() > 5.0                                     # the difference is not small
    np.testing.assert_allclose(log.tau_d_hat[-500:].mean(axis=0), missed, rtol=0.01, atol=0.02)
    assert np.abs(log.q - log.q_d).max() < 0.005


def test_the_torque_rate_and_size_are_the_arms(paper_arm):
    """An arm that takes at most 20 N m/s and 1.5 N m: no two commands of the run differ by more than 20 N m/s times
    the periods between them, and none exceeds 1.5 N m, through the ball's hit and the reaction."""
    sc = load_scenario("paper-2dof")
    arm = SimulatedArm(sc)
    arm.torque_rate_limit, arm.torque_limit = 20.0, np.full(2, 1.5)
    log = drive(arm, paper_arm, duration=6.0, protection=sc.protection.replace(strategy=1))
    steps = np.abs(np.diff(log.tau, axis=0)) / log.periods[1:, None]
    assert steps.max() <= 20.0 * sc.dt + 1e-12 and steps.max() > 0.9 * 20.0 * sc.dt   # the limit is reached
    assert np.abs(log.tau).max() <= 1.5 + 1e-12


def test_no_flag_during_the_start_up_and_flags_after_it(paper_arm):
    """Thresholds far below the noise: flags everywhere, but none in the first STARTUP seconds (the observer's own
    transient), and the reaction idle there."""
    from nsmo.live.loop import STARTUP

    sc = load_scenario("paper-2dof").replace(events=())
    log = drive(SimulatedArm(sc, noise=1e-4), paper_arm, duration=0.5,
                protection=nsmo.ProtectionParams(n=2, strategy=1, tau_s=1e-5))
    start = log.t < STARTUP
    assert log.startup_s == STARTUP and not log.flags[start].any() and not log.mode[start].any()
    assert log.flags[~start].any(axis=1).mean() > 0.9


def test_a_command_latency_is_told_to_the_observer(paper_arm):
    """An arm that applies each write 2 periods late (franka-sim does): told nothing, the loop reads the torque's
    changes as disturbances; told `latency=2`, τ̂_d is as quiet as on an arm without latency (the plant is the
    model here: τ̂_d is only the timing error), and the log records each torque where it acted."""
    q0 = load_scenario("paper-2dof").q0

    def quiet_rms(options):
        arm = open_arm(f"sim://paper-2dof{options}")
        log = drive(arm, paper_arm, target=_sine(paper_arm, q0, 1.0, arm.dt, amp=0.3, w=10.0), duration=1.0,
                    protection=nsmo.ProtectionParams(n=2, strategy=0))
        return float(np.sqrt((log.tau_d_hat[log.t > 0.2] ** 2).mean())), log

    none, base = quiet_rms("")
    blind, _ = quiet_rms("?delay=2")
    told, log = quiet_rms("?delay=2&latency=2")
    assert blind > 3 * none and told < 1.5 * none, (none, blind, told)
    np.testing.assert_array_equal(log.tau[:2], 0.0)            # nothing acted before the first write did
    np.testing.assert_allclose(log.tau[2:12], base.tau[:10], atol=1e-9)   # then each write, 2 periods on


def test_a_brake_request_ends_the_session_at_the_push(paper_arm):
    """Stop category 0 while holding: the ball at 5 s ends the session (the brakes are the arm's own); stop2 holds on."""
    from nsmo.live.loop import BRAKE_REASON

    sc = load_scenario("paper-2dof")
    log = drive(SimulatedArm(sc), paper_arm, duration=6.0, protection=sc.protection.replace(strategy="stop0"))
    assert log.stop_reason.startswith(BRAKE_REASON) and "stop0" in log.stop_reason
    assert 5.0 <= log.t[-1] <= 5.1                                        # at the ball, not before it
    log2 = drive(SimulatedArm(sc), paper_arm, duration=6.0, protection=sc.protection.replace(strategy="stop2"))
    assert log2.stop_reason == "end of the target" and (log2.mode[log2.t > 5.2] == 3).any()   # held, not resumed


def test_a_held_arm_is_reported_as_held(tmp_path):
    """nsmo drive with stop2 while the ball hits: the recording's metrics name the reaction's modes, hold included."""
    out = tmp_path / "stop2"
    proc = run_nsmo("drive", "sim://paper-2dof", "--robot", "paper_2dof", "--out", out, "--hold", "--duration", "6",
                    "--strategy", "stop2", "--quiet", "--no-html")
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    modes = [r["mode"] for r in metrics["reaction"]]
    assert "react" in modes and modes[-1] == "hold", modes
    timing = np.load(out / "drive.npz")                     # the loop's own time and the arm's write, apart
    assert timing["loop_s"].min() > 0 and timing["write_s"].min() > 0
    assert metrics["write_us"]["median"] == pytest.approx(np.median(timing["write_s"]) * 1e6)


def test_strategy_2_on_a_live_arm_takes_the_isolated_side(tmp_path, paper_arm):
    """No simulator tells a live arm's Strategy 2 where the obstacle is: ``nsmo drive --strategy 2`` takes the side of
    the contact isolated from τ̂_d unless the thresholds name one, and ``phi_p = "geometry"`` is refused before the
    arm moves."""
    out = tmp_path / "s2"
    proc = run_nsmo("drive", "sim://paper-2dof", "--robot", "paper_2dof", "--out", out, "--hold", "--duration", "1",
                    "--strategy", "2", "--quiet", "--no-html")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "inputs.json").read_text())["protection"]["phi_p"] == "isolated"
    thr = tmp_path / "thr.toml"
    thr.write_text("[protection]\ntau_s = [1.0, 2.0]\nphi_p = [-1.0, 1.0]\n")
    proc = run_nsmo("drive", "sim://paper-2dof", "--robot", "paper_2dof", "--out", tmp_path / "named", "--hold",
                    "--duration", "1", "--strategy", "2", "--thresholds", thr, "--quiet", "--no-html")
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "named" / "inputs.json").read_text())["protection"]["phi_p"] == [-1.0, 1.0]
    with pytest.raises(nsmo.ConfigError, match="key 'phi_p' = 'geometry'"):
        drive(SimulatedArm(load_scenario("paper-2dof")), paper_arm, duration=1.0,
              protection=nsmo.ProtectionParams(n=2, strategy=2, phi_p="geometry"))
