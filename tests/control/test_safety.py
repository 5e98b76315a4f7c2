"""The reactions of nsmo.control.safety: their parameters, their references, and what they never do."""

import numpy as np
import pytest

import nsmo
from nsmo.control.safety import SafetyReaction
from nsmo.detect import REACTIONS, ProtectionParams
from nsmo.errors import ConfigError


def test_strategy_names_and_resume_defaults():
    for name in REACTIONS:
        p = ProtectionParams(n=2, strategy=name)
        assert p.reaction == name
        assert p.resume_mode == ("acknowledge" if name.startswith("stop") or name == "retract" else "auto")
    assert ProtectionParams(n=2, strategy="2").strategy == 2          # as a command line gives it
    assert ProtectionParams(n=2, strategy=2).reaction is None
    assert ProtectionParams(n=2, strategy="float", resume="acknowledge").resume_mode == "acknowledge"


@pytest.mark.parametrize("kw, key", [({"strategy": "stop3"}, "strategy"), ({"strategy": "stop0", "resume": "never"}, "resume"),
                                     ({"strategy": 2, "resume": "acknowledge"}, "resume"),
                                     ({"stop_decel": [1.0, -1.0]}, "stop_decel"), ({"retract_distance": 0.0}, "retract_distance"),
                                     ({"admittance_damping": 0.0}, "admittance_damping"),
                                     ({"hold_poles": [-10.0, 5.0]}, "hold_poles"), ({"hold_poles": [-1.0]}, "hold_poles"),
                                     ({"hold_poles": [[-1.0, -2.0]] * 3}, "hold_poles")])
def test_bad_reaction_parameters_are_named(kw, key):
    with pytest.raises(ConfigError) as exc:
        ProtectionParams(n=2, **kw)
    assert exc.value.key == key


def test_replace_with_a_paper_strategy_drops_the_reactions_resume():
    p = ProtectionParams(n=2, strategy="stop2", resume="acknowledge")
    assert p.replace(strategy=0).resume is None
    assert p.replace(strategy="retract").resume == "acknowledge"
    assert "resume" not in ProtectionParams(n=2, strategy="stop1").table()


def test_controlled_stop_reaches_rest_at_the_deceleration_on_every_joint_together():
    p = ProtectionParams(n=3, strategy="stop2", stop_decel=[10.0, 20.0, 40.0])
    dt = 1e-3
    sr = SafetyReaction(p, dt, np.full(3, np.inf))
    v0 = np.array([0.5, -0.5, 0.1])
    sr.begin(np.zeros(3), v0, np.ones(3))
    T = 0.05                                   # max(0.5/10, 0.5/20, 0.1/40)
    refs = np.array([sr.step(np.zeros(3), True).copy() for _ in range(80)])
    k_T = int(round(T / dt)) - 1
    assert np.allclose(refs[k_T:, 1], 0.0, atol=1e-12)                       # at rest from T on, all joints
    assert np.all(np.abs(refs[:, 2]) <= np.array([10.0, 20.0, 40.0]) + 1e-9)  # never beyond the deceleration
    assert np.allclose(refs[-1, 0], v0 * T / 2)                              # stopped where the ramp ends
    assert sr.done and not sr.brake and not sr.gravity_only


def test_retract_moves_its_distance_along_the_disturbance_within_the_limits():
    p = ProtectionParams(n=2, strategy="retract", retract_distance=0.1, retract_speed=0.4, stop_decel=40.0)
    sr = SafetyReaction(p, 1e-3, np.array([0.3, np.inf]))
    tau = np.array([3.0, -4.0])
    sr.begin(np.zeros(2), np.zeros(2), tau)
    refs = np.array([sr.step(tau, True).copy() for _ in range(2000)])
    moved = refs[-1, 0]
    assert np.linalg.norm(moved) == pytest.approx(0.1, rel=1e-9)
    assert np.allclose(moved / np.linalg.norm(moved), tau / np.linalg.norm(tau))      # along τ̂_d: the way it pushes
    assert np.abs(refs[:, 1, 0]).max() <= 0.3 + 1e-12                                  # joint 1's velocity limit
    assert sr.done


def test_admittance_yields_only_to_what_stands_above_the_threshold():
    p = ProtectionParams(n=2, strategy="admittance", tau_s=[1.0, 1.0], admittance_mass=0.1, admittance_damping=10.0,
                         retract_speed=5.0)
    sr = SafetyReaction(p, 1e-3, np.full(2, np.inf))
    sr.begin(np.zeros(2), np.zeros(2), np.zeros(2))
    tau = np.array([3.0, 0.8])                     # 2 N m above the threshold on joint 1, below it on joint 2
    for _ in range(500):
        ref = sr.step(tau, True)
    assert ref[1][0] == pytest.approx(2.0 / 10.0, rel=1e-3)      # D Δ̇ = τ − τ_s at steady state
    assert ref[1][1] == 0.0


@pytest.fixture(scope="module")
def ur5():
    return nsmo.load_robot("ur5")


def _cycle(robot, strategy, **kw):
    dt = 1e-3
    og = nsmo.design_observer(robot, dt)
    cg = nsmo.design_controller(robot, og)
    return nsmo.ControlCycle(robot, og, cg, ProtectionParams(n=robot.n, strategy=strategy, tau_s=5.0, **kw), dt)


def _push(cycle, q, tau_d_like, steps):
    """Drive the cycle at a fixed reading while a torque-like innovation makes its flag rise (the observer reads a
    fixed pose whose commanded torque does not hold it: a disturbance)."""
    z = np.zeros(cycle.n)
    for _ in range(steps):
        cycle.step(q, q, z, z, u_applied=cycle.u + tau_d_like)
    return cycle


def test_stop0_drops_to_the_gravity_torque_and_asks_for_the_brakes(ur5):
    q = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    c = _push(_cycle(ur5, "stop0"), q, np.r_[0.0, 40.0, 0.0, 0.0, 0.0, 0.0], 200)
    assert c.reference.mode in ("react", "hold") and c.brake
    g = ur5.gravity(c.estimate.q)
    assert np.allclose(c.u, g)                             # the gravity-holding torque, never zero
    assert np.abs(g).max() > 10.0


def test_a_stopped_arm_does_not_resume_until_acknowledged(ur5):
    q = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    c = _push(_cycle(ur5, "stop2"), q, np.r_[0.0, 40.0, 0.0, 0.0, 0.0, 0.0], 100)
    assert c.protection.flagger.any
    assert not c.acknowledge()                             # refused while the flag is up
    z = np.zeros(6)
    for _ in range(3000):                                  # the push ends; the flag falls; still held
        c.step(q, q, z, z)
    assert not c.protection.flagger.any and c.reference.mode == "hold"
    assert c.acknowledge()
    c.step(q, q, z, z)
    assert c.reference.mode in ("return", "track")


def test_stop2_holds_with_its_own_poles_and_the_task_gets_its_gains_back(ur5):
    """With ``hold_poles`` the controller's position and velocity gains are the hold's from the flag until the arm
    returns to its task, where the controller's are back; a pose held with them gives way less to the same push."""
    q = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    n, z = 6, np.zeros(6)
    soft = _push(_cycle(ur5, "stop2"), q, np.r_[0.0, 40.0, 0.0, 0.0, 0.0, 0.0], 100)
    c = _cycle(ur5, "stop2", hold_poles=[-160.0, -320.0])
    rows = c.controller.buffer[nsmo.control._kernels.C_P + 4 * n:nsmo.control._kernels.C_P + 5 * n]   # B⁺K
    assert np.allclose(np.diag(rows[:, :n]), -20.0 * 40.0)          # design_controller's default poles
    _push(c, q, np.r_[0.0, 40.0, 0.0, 0.0, 0.0, 0.0], 100)
    assert c.reference.mode in ("react", "hold")
    assert np.allclose(np.diag(rows[:, :n]), -160.0 * 320.0) and np.allclose(np.diag(rows[:, n:]), -480.0)
    assert abs(c.u[1] - soft.u[1]) > 1.0                    # the same push answered by another torque
    held = c.reference.q_d.copy()
    for _ in range(3000):                                  # the push ends, and the arm is where it is held
        c.step(held, q, z, z)
    assert c.acknowledge()
    c.step(q, q, z, z)
    assert c.reference.mode in ("return", "track")
    assert np.allclose(np.diag(rows[:, :n]), -20.0 * 40.0) and np.allclose(np.diag(rows[:, n:]), -60.0)


def test_hold_poles_the_period_cannot_carry_are_refused(ur5):
    with pytest.raises(nsmo.DesignError, match="hold_poles"):
        _cycle(ur5, "stop2", hold_poles=[-300.0, -600.0])
    _cycle(ur5, "retract", hold_poles=[-300.0, -600.0])        # retract ignores them


def test_retract_follows_the_isolated_contact_with_phi_p_isolated():
    """With phi_p = "isolated", retract moves along the torque of the contact fitted to τ̂_d (what one contact
    explains), not along τ̂_d's own direction, which also carries the estimate's error."""
    from nsmo.control.reaction import Protection
    from nsmo.estimation import Estimate

    p = ProtectionParams(n=2, strategy="retract", tau_s=1.0, retract_distance=0.1, phi_p="isolated")
    fitted = np.array([4.0, 1.0])
    calls = []

    def isolated():
        calls.append(1)
        return fitted

    for contact_torque, direction in ((None, np.array([3.0, 3.0])), (isolated, fitted)):
        prot = Protection(p, 1e-3)
        prot.contact_torque = contact_torque
        est = Estimate(q=np.zeros(2), v=np.zeros(2), tau_d=np.array([3.0, 3.0]), f_d=np.zeros(2), s=np.zeros(2))
        for _ in range(2000):
            out = prot.reference(np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), est)
        moved = out.q_d / np.linalg.norm(out.q_d)
        np.testing.assert_allclose(moved, direction / np.linalg.norm(direction), atol=1e-9)
    assert len(calls) == 1                          # retract reads the direction once, when it begins


def test_the_cycle_gives_retract_the_isolated_direction(ur5):
    c = _cycle(ur5, "retract", phi_p="isolated")
    assert c.isolator is not None and c.protection.contact_torque is not None
    assert _cycle(ur5, "retract").protection.contact_torque is None


def test_with_a_torque_rate_limit_the_held_stop_is_smooth_and_within_the_drives_jerk():
    """On drives that limit the torque rate, stop2's controlled stop has no step in q̈ (it starts at 0), keeps its peak
    deceleration within stop_decel and its jerk within what the drives can follow (R/M_ii); stop1 keeps its constant
    deceleration (the brakes end it)."""
    p = ProtectionParams(n=2, strategy="stop2", stop_decel=40.0)
    jerk = np.array([3000.0, 800.0])
    sr = SafetyReaction(p, 1e-3)
    sr.stop_jerk = lambda q: jerk
    v0 = np.array([1.0, -0.5])
    sr.begin(np.zeros(2), v0, np.zeros(2))
    refs = np.array([sr.step(np.zeros(2), True).copy() for _ in range(400)])
    acc = refs[:, 2]
    assert np.abs(acc[0]).max() < 0.05 * 40.0 and np.abs(acc).max() <= 40.0 + 1e-9
    assert (np.abs(np.diff(acc, axis=0)) / 1e-3 <= 1.01 * jerk).all()
    assert np.allclose(refs[-1, 1], 0.0) and sr.done
    stop1 = SafetyReaction(ProtectionParams(n=2, strategy="stop1", stop_decel=40.0), 1e-3)
    stop1.stop_jerk = lambda q: jerk
    stop1.begin(np.zeros(2), v0, np.zeros(2))
    assert stop1.step(np.zeros(2), True)[2][0] == pytest.approx(-40.0)


def test_with_a_torque_rate_limit_retract_moves_no_faster_than_the_feedback_can_follow():
    """Retract from rest along d = τ̂_c/|τ̂_c| on drives with jerk capacity R/M_ii and a controller of position gain k:
    every joint's reference speed stays within RETRACT_RATE_SHARE · (R/M_ii) / k (the feedback's torque slew against
    an arm held back, within that share of the rate), below retract_speed, and the retract still covers its
    distance; without the controller's gain it runs at retract_speed."""
    from nsmo.control.safety import RETRACT_RATE_SHARE

    p = ProtectionParams(n=2, strategy="retract", retract_speed=0.5, retract_distance=0.05)
    jerk, k, tau = np.array([833.0, 2000.0]), np.array([3200.0, 3200.0]), np.array([-3.0, -4.0])

    def speeds(stiffness):
        sr = SafetyReaction(p, 1e-3)
        sr.stop_jerk, sr.stiffness = (lambda q: jerk), stiffness
        sr.begin(np.zeros(2), np.zeros(2), tau)
        refs = np.array([sr.step(tau, True).copy() for _ in range(1500)])
        return np.abs(refs[:, 1]).max(axis=0), refs[-1, 0]

    capped, end = speeds(k)
    assert (capped <= RETRACT_RATE_SHARE * jerk / k + 1e-9).all()
    assert capped[0] == pytest.approx(RETRACT_RATE_SHARE * jerk[0] / k[0], rel=0.02)      # the tighter joint sets it
    np.testing.assert_allclose(end, 0.05 * tau / np.linalg.norm(tau), atol=1e-9)            # the whole distance
    free, _ = speeds(None)
    assert free.max() == pytest.approx(0.5 * 0.8, rel=0.02)        # retract_speed along s, |d_2| = 0.8 of it on joint 2


def test_with_a_torque_rate_limit_admittance_yields_no_faster_than_the_feedback_can_follow():
    """A step of τ̂_c well above τ_s on drives with jerk capacity R/M_ii and a controller of gains k (position) and c
    (velocity): Δ̇ stays within RETRACT_RATE_SHARE · (R/M_ii) / k and changes by at most that share of (R/M_ii) / c
    per second, and it still yields along τ̂_c; without the gains, the virtual mass's step of acceleration."""
    from nsmo.control.safety import RETRACT_RATE_SHARE

    p = ProtectionParams(n=2, strategy="admittance", tau_s=np.array([1.0, 1.0]), admittance_mass=0.2,
                         admittance_damping=5.0, retract_speed=0.5)
    jerk, k, c, tau = np.array([833.0, 2000.0]), np.full(2, 3200.0), np.full(2, 120.0), np.array([9.0, -5.0])

    def offsets(gains):
        sr = SafetyReaction(p, 1e-3)
        sr.stop_jerk = lambda q: jerk
        sr.stiffness, sr.damping = gains
        sr.begin(np.zeros(2), np.zeros(2), tau)
        return np.array([sr.step(tau, True)[1].copy() for _ in range(400)])      # q̇ of the reference: Δ̇

    v = offsets((k, c))
    vmax, amax = RETRACT_RATE_SHARE * jerk / k, RETRACT_RATE_SHARE * jerk / c
    assert (np.abs(v) <= vmax + 1e-12).all() and (np.abs(np.diff(v, axis=0)) <= amax * 1e-3 + 1e-12).all()
    np.testing.assert_allclose(np.abs(v[-1]), vmax, rtol=1e-9)                # it yields, at what the drive allows
    assert np.all(np.sign(v[-1]) == np.sign(tau))
    free = offsets((None, None))
    assert np.abs(free[0]).max() == pytest.approx(1e-3 * (9.0 - 1.0) / 0.2, rel=1e-9)     # dt (|τ| − τ_s) / M


def test_stop2_holds_a_ur5_behind_a_1000_Nm_per_s_drive():
    """libfranka's torque-rate limit: with the steps of a constant deceleration the held stop diverged after a ball;
    smooth, it comes to rest."""
    from nsmo.report.metrics import scenario_metrics
    from nsmo.sim import run_experiment
    from nsmo.sim.reactions import reaction_case

    sc = reaction_case("ur5", "ball", 0.25, "stop2", torque_rate_limit=1000.0)
    runs = run_experiment(sc)
    event = scenario_metrics(sc, runs.protected, runs.unprotected, sc.protection.tau_s)["runs"]["protected"]["events"][0]
    assert event["detected"] and event["reaction"]["rest_s"] is not None and event["reaction"]["rest_s"] < 0.3
    # held as stiffly as the UR5 is without a rate limit (nsmo.sim.reactions.HOLD_POLES), it diverges: the rate-limited
    # cases keep the controller's poles
    stiff = reaction_case("ur5", "ball", 0.25, "stop2", torque_rate_limit=1000.0, hold_poles=[-160.0, -320.0])
    with pytest.raises(nsmo.NsmoError, match="physically plausible"):
        run_experiment(stiff)
