"""Environment: the rope pulls only when taut, the ball pushes only in contact, friction states."""

import numpy as np
import pytest

import nsmo
from nsmo.sim.environment import Ball, Environment, PlantFriction, Rope, TorqueEvent


def make_rope(robot, anchor, length=0.3, k=100.0):
    rope = Rope("r", "end_effector", start=0.0, end=10.0, stiffness=k, damping=0.0, length=length,
                anchor=np.asarray(anchor, float))
    env = Environment(robot, [rope])
    env.discrete_update(0.0, 1e-3, np.zeros(2), np.zeros(2))
    return rope, env


def test_rope_pulls_only_when_taut(paper_arm):
    q, v = np.array([0.3, 0.4]), np.zeros(2)
    p = paper_arm.frame_position(q)
    # Anchor 0.5 m away along x: stretch 0.2 m beyond the 0.3 m rest length.
    rope, env = make_rope(paper_arm, p + [0.5, 0.0, 0.0])
    tau, _ = env.evaluate(0.1, q, v, env.z, record=True)
    f = np.array([100.0 * 0.2, 0.0, 0.0])
    np.testing.assert_allclose(tau, paper_arm.frame_jacobian(q).T @ f, atol=1e-10)
    assert env.forces[0] == pytest.approx(20.0)
    # Slack (anchor closer than the rest length): no force.
    rope, env = make_rope(paper_arm, p + [0.2, 0.0, 0.0])
    tau, _ = env.evaluate(0.1, q, v, env.z, record=True)
    np.testing.assert_array_equal(tau, 0.0)
    assert env.forces[0] == 0.0
    # Outside its time window: no force either.
    rope, env = make_rope(paper_arm, p + [0.5, 0.0, 0.0])
    rope.end = 0.05
    tau, _ = env.evaluate(0.1, q, v, env.z)
    np.testing.assert_array_equal(tau, 0.0)


def test_rope_never_pushes(paper_arm):
    """Moving towards the anchor with damping would give a negative tension: clipped at zero."""
    q = np.array([0.0, 0.0])
    p = paper_arm.frame_position(q)
    rope = Rope("r", "end_effector", start=0.0, end=1.0, stiffness=100.0, damping=1e4, length=0.3,
                anchor=p + [0.3001, 0.0, 0.0])
    env = Environment(paper_arm, [rope])
    env.discrete_update(0.0, 1e-3, q, np.zeros(2))
    v = np.array([5.0, 0.0])  # the tip moves towards +y; use a velocity towards the anchor instead
    J = paper_arm.frame_jacobian(q)
    v = np.linalg.lstsq(J[:2], np.array([1.0, 0.0]), rcond=None)[0]
    tau, _ = env.evaluate(0.1, q, v, env.z, record=True)
    np.testing.assert_array_equal(tau, 0.0)


def test_ball_pushes_only_in_contact_and_bounces(paper_arm):
    q = np.array([0.0, 0.0])
    ball = Ball("b", "link2", start=0.0, direction=np.array([0.0, 1.0, 0.0]), segment=([0, 0, 0], [0.26, 0, 0]),
                speed=1.0, mass=0.5, radius=0.04, link_radius=0.02, at=0.5, gap=0.01, stiffness=3000.0, damping=0.5)
    env = Environment(paper_arm, [ball])
    env.discrete_update(0.0, 1e-3, q, np.zeros(2))
    # Launched 1 cm before contact, moving +y towards link 2 (which lies along x).
    tau, zdot = env.evaluate(0.0, q, np.zeros(2), env.z, record=True)
    np.testing.assert_array_equal(tau, 0.0)
    assert env.forces[0] == 0.0
    np.testing.assert_allclose(zdot[:3], [0.0, 1.0, 0.0], atol=1e-12)
    # Push it 5 mm into the link: the force pushes the link towards +y (positive joint torques)
    # and the ball back towards -y.
    z = env.z.copy()
    z[1] += 0.015
    tau, zdot = env.evaluate(0.0, q, np.zeros(2), z, record=True)
    F = 3000.0 * 0.005**1.5 * (1 + 0.5 * 1.0)
    assert env.forces[0] == pytest.approx(F, rel=1e-9)
    assert tau[0] > 0 and tau[1] > 0
    assert zdot[4] == pytest.approx(-F / 0.5, rel=1e-9)
    # The contact point's Jacobian maps the force: τ = Jᵀ(0, F, 0) at x = 0.25 + 0.13 on the arm.
    J = paper_arm.frame_jacobian(q, "link2", [0.13, 0.0, 0.0])
    np.testing.assert_allclose(tau, J.T @ np.array([0.0, F, 0.0]), rtol=1e-9)


def test_plant_friction_static_then_coulomb(paper_arm):
    fr = PlantFriction(coulomb=[0.1, 0.1], static=[1.0, 0.5], stick_time=0.2, stick_velocity=0.01)
    fr.bind(paper_arm)
    np.testing.assert_allclose(fr.level, [1.0, 0.5])          # starts at rest: stuck
    fr.update(1e-3, np.array([0.5, 0.0]))
    np.testing.assert_allclose(fr.level, [0.1, 0.5])          # joint 1 broke away
    for _ in range(199):
        fr.update(1e-3, np.array([0.0, 0.0]))
    np.testing.assert_allclose(fr.level, [0.1, 0.5])
    fr.update(1e-3, np.array([0.0, 0.0]))                     # 0.2 s at rest: stuck again
    np.testing.assert_allclose(fr.level, [1.0, 0.5])
    np.testing.assert_allclose(fr.torque(np.array([1.0, -1.0])), [-1.0 * np.tanh(50), 0.5 * np.tanh(50)])


def test_torque_event_shapes(paper_arm):
    for shape, mid in (("constant", 1.0), ("pulse", 1.0), ("ramp", 0.5)):
        e = TorqueEvent("x", start=1.0, end=2.0, torque=np.array([2.0, -1.0]), shape=shape)
        e.bind(paper_arm)
        np.testing.assert_allclose(e.value(1.5), mid * np.array([2.0, -1.0]))
        assert e.value(0.5) is None and e.value(2.0) is None
    with pytest.raises(nsmo.ConfigError, match="torque"):
        TorqueEvent("x", 0.0, 1.0, np.array([1.0])).bind(paper_arm)


def test_negative_stiffness_refused(paper_arm):
    with pytest.raises(nsmo.ConfigError, match="key 'stiffness' = -5"):
        Environment(paper_arm, [Rope("r", "end_effector", 0.0, 1.0, stiffness=-5.0)])


def test_plant_clock_has_no_drift(paper_arm):
    """Events start on their sample: the plant's time is steps x dt exactly, not a sum of sub-steps."""
    from nsmo.sim import Plant

    plant = Plant(paper_arm, 1e-3, substeps=3)
    for _ in range(1500):
        plant.step(np.zeros(2))
    assert plant.t == 1.5


def test_a_wall_placed_ahead_pushes_back_along_its_normal_only_when_pressed():
    from nsmo.sim.environment import Environment, Wall

    robot = nsmo.load_robot("ur5")
    q = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    v = np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    wall = Wall(name="w", frame=robot.end_effector, start=0.0, gap=0.01, stiffness=10_000.0)
    env = Environment(robot, [wall])
    env.discrete_update(0.0, 1e-3, q, v)
    tau, F = wall.force(0.0, env.kin, q, v)
    assert tau is None and F == 0.0                                # 1 cm clear of it
    p, pdot, J = env.kin.point(wall.fid, wall.offset, v)
    dq = np.linalg.pinv(J) @ (-wall.outward_normal * 0.015)                # 1.5 cm forward: 5 mm into it
    tau, F = wall.force(0.0, env.kin, q + dq, np.zeros(6))
    assert F == pytest.approx(10_000.0 * 0.005, rel=0.05)
    env.kin.at(q + dq)
    _, _, J2 = env.kin.point(wall.fid, wall.offset, np.zeros(6))
    assert np.allclose(tau, J2.T @ (F * wall.outward_normal))


def test_wall_events_are_read_checked_and_written_back(tmp_path):
    from nsmo.errors import ConfigError
    from nsmo.sim.scenario import load_scenario, scenario_toml

    base = 'robot = "ur5"\nduration = 1.0\n[reference]\nkind = "sinusoid"\n'
    bad = tmp_path / "bad.toml"
    bad.write_text(base + '[[events]]\nkind = "wall"\nstart = 0.5\nnormal = [1.0, 0.0, 0.0]\n')
    with pytest.raises(ConfigError, match=r"events\[0\]\.plane"):
        load_scenario(bad)
    good = tmp_path / "good.toml"
    good.write_text(base + '[[events]]\nkind = "wall"\nname = "w"\nstart = 0.5\nstiffness = 5000.0\n')
    sc = load_scenario(good)
    assert sc.events[0].kind == "wall" and sc.events[0].stiffness == 5000.0
    again = tmp_path / "again.toml"
    again.write_text(scenario_toml(sc))
    assert load_scenario(again).events[0].stiffness == 5000.0


def test_brakes_stop_a_joint_and_hold_it_against_gravity():
    from nsmo.sim.plant import Plant

    robot = nsmo.load_robot("ur5")
    q0 = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    plant = Plant(robot, 1e-3, substeps=2, q0=q0, v0=np.r_[0.0, 0.5, 0.0, 0.0, 0.0, 0.0], brake_delay=0.005)
    held = None
    for k in range(200):
        plant.set_brake(True)
        plant.step(np.zeros(6))                 # no torque at all: gravity alone, against the brakes
        if k == 20:
            held = plant.q.copy()
    assert plant.braking and np.all(plant.v == 0.0)
    assert np.allclose(plant.q, held)              # locked where it stopped, 180 ms on
    assert np.abs(plant.q - q0).max() < 0.01       # 0.5 rad/s for 5 ms, then the brake's stop
    plant.set_brake(False)
    plant.step(np.zeros(6))
    assert np.abs(plant.v).max() > 0.0             # released: it falls


def test_strategy_2_geometry_sees_a_wall_on_the_side_the_arm_moves_towards():
    from nsmo.sim.environment import Environment, Wall

    robot = nsmo.load_robot("ur5")
    q = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    v = np.array([0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    env = Environment(robot, [Wall(name="w", frame=robot.end_effector, start=0.0, gap=0.01)])
    env.discrete_update(0.0, 1e-3, q, v)
    side = env.obstacle_side(q)
    assert side is not None and side[1] < 0          # q̇_2 > 0 drives the point into the wall: the obstacle is there


def test_a_push_is_its_force_through_the_point_jacobian_and_turns_with_the_link():
    import pinocchio as pin

    from nsmo.sim.environment import Environment, Push

    robot = nsmo.load_robot("ur5")
    q = np.array([0.3, -1.2, 1.2, -1.5, -1.5, 0.0])
    seg = (np.zeros(3), np.array([0.0, 0.0, 0.4]))
    push = Push(name="p", frame="forearm_link", start=1.0, end=1.1, force=30.0, direction=[0.0, 2.0, 0.0],
                segment=seg, at=0.5, shape="pulse")
    env = Environment(robot, [push])
    assert push.force_at(0.99, env.kin, q, np.zeros(6)) == (None, 0.0)
    tau, f = push.force_at(1.05, env.kin, q, np.zeros(6))          # the half-sine's top
    assert f == pytest.approx(30.0)
    # against Pinocchio directly: the point [0, 0, 0.2] of the forearm, the force along the forearm's y
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId("forearm_link")
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    R = data.oMf[fid].rotation
    J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    point = R @ np.array([0.0, 0.0, 0.2])
    Jp = J[:3] - pin.skew(point) @ J[3:]
    np.testing.assert_allclose(tau, Jp.T @ (30.0 * R @ [0.0, 1.0, 0.0]), atol=1e-10)
    assert push.force_at(1.025, env.kin, q, np.zeros(6))[1] == pytest.approx(30.0 * np.sin(np.pi / 4))
    assert push.force_at(1.1, env.kin, q, np.zeros(6)) == (None, 0.0)


def test_push_events_are_read_checked_and_written_back(tmp_path):
    from nsmo.errors import ConfigError
    from nsmo.sim import run_scenario
    from nsmo.sim.scenario import load_scenario, scenario_toml

    base = 'robot = "ur5"\nduration = 1.0\n[reference]\nkind = "sinusoid"\n[[events]]\nkind = "push"\nstart = 0.5\n'
    for extra, key in (('end = 0.6\nforce = 10.0\n', "direction"), ('end = 0.4\nforce = 1.0\ndirection = [1, 0, 0]\n', "end"),
                       ('end = 0.6\nforce = -1.0\ndirection = [1, 0, 0]\n', "force"),
                       ('end = 0.6\nforce = 1.0\ndirection = [1, 0, 0]\nat = 2.0\n', "at")):
        (tmp_path / "bad.toml").write_text(base + extra)
        with pytest.raises(ConfigError, match=rf"events\[0\]\.{key}"):
            load_scenario(tmp_path / "bad.toml")
    (tmp_path / "good.toml").write_text(base + 'end = 0.6\nforce = 20.0\ndirection = [0, 1, 0]\nshape = "constant"\n')
    sc = load_scenario(tmp_path / "good.toml")
    assert sc.events[0].kind == "push" and sc.events[0].frame == "wrist_1_link"      # @link:mid of the UR5
    (tmp_path / "again.toml").write_text(scenario_toml(sc))
    again = load_scenario(tmp_path / "again.toml")
    assert again.events[0].force == 20.0 and np.allclose(again.events[0].segment[1], sc.events[0].segment[1])
    log = run_scenario(sc, protected=False)
    on = np.flatnonzero(log.force[:, 0] > 0)
    # a period's force is its peak over the plant's step from t_k to t_k + dt: the push starting at 0.5 s shows in the
    # period from 0.499 s
    assert (on[0], on[-1]) == (499, 599) and np.allclose(log.force[on, 0], 20.0)


def test_stick_friction_holds_a_joint_below_the_static_level_and_the_truth_says_how_hard():
    """Karnopp's stick band: held against 2.9 N m with F_s = 3 N m (not a micro-radian of creep in 0.5 s, where the
    smooth law creeps), broken away at 3.2 N m and then sliding on Coulomb; the true τ_d is the holding torque."""
    from nsmo.sim import Plant
    from nsmo.sim.environment import Environment, PlantFriction

    robot = nsmo.load_robot("ur5")
    q0 = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])

    def hold(push, stick=True):
        fr = PlantFriction(coulomb=np.full(6, 1.0), static=np.full(6, 3.0), stick=stick, stribeck_velocity=0.02)
        env = Environment(robot, [], fr)
        plant = Plant(robot, 1e-3, substeps=2, q0=q0)
        for k in range(500):
            env.discrete_update(k * 1e-3, 1e-3, plant.q, plant.v)
            u = robot.nonlinear_effects(plant.q, np.zeros(6)).copy()
            u[1] += push
            tau = plant.step(u, env)
        return plant.q - q0, tau

    moved, tau = hold(2.9)
    assert np.abs(moved).max() < 2e-6
    np.testing.assert_allclose(tau, [0, -2.9, 0, 0, 0, 0], atol=1e-4)       # every joint stuck: all of it on joint 2
    moved, tau = hold(3.2)
    assert moved[1] > 0.05 and tau[1] == pytest.approx(-1.0, abs=0.01)       # sliding: Coulomb, Stribeck gone
    moved, _ = hold(2.9, stick=False)                                       # the smooth law: it creeps
    assert abs(moved[1]) > 1e-3


@pytest.mark.parametrize("name", ["paper_2dof", "ur5", "panda"])
def test_frames_from_the_joint_jacobians_are_pinocchios_bit_for_bit(name):
    """The environment's kinematics read a frame's placement through views of Pinocchio's data and form its Jacobian
    from the joints' (a kernel): the same numbers as Pinocchio's getFrameJacobian, to the bit, on every frame."""
    import pinocchio as pin

    robot = nsmo.load_robot(name)
    kin = Environment(robot).kin
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = robot.random_configuration(rng)
        kin.at(q)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for fid in range(model.nframes):
            R, p, J6 = kin.frame(fid)
            np.testing.assert_array_equal(J6, pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED))
            np.testing.assert_array_equal(R, data.oMf[fid].rotation)
            np.testing.assert_array_equal(p, data.oMf[fid].translation)


def test_events_add_their_torques_in_order_and_a_ball_its_derivative(paper_arm):
    """Two ropes and a ball at once: the environment's torque is the events' own, added in order (the first on zero),
    and the ball's derivative is [ċ, F n̂ / m]; the buffers are reused, the values not."""
    ropes = [Rope(name=f"r{i}", frame="end_effector", start=0.0, end=1.0, length=0.1, stiffness=100.0 + 7.0 * i,
                  anchor=np.array(a)) for i, a in enumerate(([1.0, 1.0, 0.0], [-1.0, 0.5, 0.2]))]
    ball = Ball(name="b", frame="link2", start=0.0, direction=[0.0, 1.0, 0.0], segment=([0, 0, 0], [0.3, 0, 0]),
                speed=1.0, gap=0.0, stiffness=3000.0)
    env = Environment(paper_arm, ropes + [ball])
    q, v = np.array([0.3, 0.4]), np.array([0.5, -0.4])
    env.discrete_update(0.0, 1e-3, q, v)
    z = env.z.copy()
    z[:3] += 0.5 * z[3:] * 1e-2 - 0.002 * z[3:] / np.linalg.norm(z[3:])   # the ball 2 mm into the link
    tau, zdot = env.event_torque(0.001, q, v, z, record=True)
    parts = [r.force(0.001, env.kin, q, v)[0].copy() for r in ropes]
    tb, F, acc = ball.force(0.001, env.kin, q, v, z)
    assert F > 0 and all(p is not None for p in parts)
    np.testing.assert_array_equal(tau, ((np.zeros(2) + parts[0]) + parts[1]) + tb)
    np.testing.assert_array_equal(zdot, np.concatenate([z[3:], acc]))
    assert np.linalg.norm(acc) == pytest.approx(F / ball.mass)
    np.testing.assert_array_equal(env.forces[2], F)


def test_plant_step_writes_its_torque_into_out_and_refuses_a_wrong_one(paper_arm):
    from nsmo.errors import InputError
    from nsmo.sim import Plant

    env = Environment(paper_arm, [], PlantFriction(coulomb=[0.05, 0.05], static=[0.2, 0.2]))
    a, b = Plant(paper_arm, 1e-3, substeps=2), Plant(paper_arm, 1e-3, substeps=2)
    out = np.full(2, np.nan)
    for k in range(30):
        u = np.array([0.4, -0.3]) * np.sin(0.1 * k)
        env.discrete_update(k * 1e-3, 1e-3, a.q, a.v)
        ret = a.step(u, env, out)
        assert ret is out and np.array_equal(out, b.step(u, env))   # the same torque, written where asked
    assert np.abs(out).max() > 0
    state = a.state.copy()
    for bad in (np.zeros(3), np.zeros(2, dtype=np.float32), [0.0, 0.0]):
        with pytest.raises(InputError, match="out"):
            a.step(np.zeros(2), env, bad)
        np.testing.assert_array_equal(a.state, state)                # nothing changed
