"""Robot model: the paper arm's Section IV dynamics, structural properties, bad input."""

import warnings

import numpy as np
import pytest

import nsmo
from nsmo.model import Robot
from _shared import CART_POLE

# --------------------------------------------------------------------------- paper arm


def paper_M(q2):
    c = np.cos(q2)
    return np.array([[0.442 + 0.0286 * c, 0.0088 + 0.0143 * c], [0.0088 + 0.0143 * c, 0.2226]])


def test_paper_mass_matrix_exact(paper_arm, rng):
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, 2)
        np.testing.assert_allclose(paper_arm.mass_matrix(q), paper_M(q[1]), atol=1e-9, rtol=0)


def test_paper_coriolis_matches_printed_values(paper_arm, rng):
    for _ in range(300):
        q = rng.uniform(-np.pi, np.pi, 2)
        v = rng.uniform(-3, 3, 2)
        s = np.sin(q[1])
        cv = paper_arm.coriolis_matrix(q, v) @ v
        # Exact: h = m2 l1 lc2 = 0.0143, C q̇ = [-h s (2 q̇1 q̇2 + q̇2²), h s q̇1²].
        exact = np.array([-0.0143 * s * (2 * v[0] * v[1] + v[1] ** 2), 0.0143 * s * v[0] ** 2])
        np.testing.assert_allclose(cv, exact, atol=1e-10)
        # The paper's printed C (0.029, 0.014) agrees within its printed rounding (half a unit in 1e-3).
        printed = np.array([-0.029 * s * v[0] * v[1] - 0.014 * s * v[1] ** 2, 0.014 * s * v[0] ** 2])
        bound = 0.0005 * np.abs(s) * np.array([abs(v[0] * v[1]) + v[1] ** 2, v[0] ** 2]) + 1e-12
        assert np.all(np.abs(cv - printed) <= bound)


def test_paper_friction_and_no_gravity(paper_arm, rng):
    for _ in range(50):
        q, v = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        np.testing.assert_allclose(paper_arm.friction(v), 2.6e-4 * v, rtol=1e-12)
        np.testing.assert_allclose(paper_arm.gravity(q), 0.0, atol=1e-12)
    assert paper_arm.end_effector == "end_effector"
    # End effector: link lengths 0.25 and 0.26 m.
    q = np.array([0.4, -0.9])
    p = paper_arm.frame_position(q)
    np.testing.assert_allclose(p[:2], [0.25 * np.cos(0.4) + 0.26 * np.cos(-0.5), 0.25 * np.sin(0.4) + 0.26 * np.sin(-0.5)], atol=1e-12)


def test_paper_arm_links_are_physical(paper_arm):
    for inertia in paper_arm.model.inertias[1:]:
        assert inertia.mass > 0
        eig = np.linalg.eigvalsh(inertia.inertia)
        assert np.all(eig > 0)
        # Triangle inequality of principal moments (a physically valid rigid body).
        assert eig[0] + eig[1] >= eig[2] - 1e-15
    assert np.all(paper_arm.armature > 0)


# --------------------------------------------------------------------------- structure, any arm


@pytest.mark.parametrize("name", ["paper_2dof", "ur5", "panda"])
def test_mass_spd_and_skew_symmetry(name, rng):
    robot = nsmo.load_robot(name)
    h = 1e-6
    for _ in range(20):
        q = robot.random_configuration(rng)
        v = rng.uniform(-2, 2, robot.n)
        M = robot.mass_matrix(q)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0
        Mdot = (robot.mass_matrix(q + h * v) - robot.mass_matrix(q - h * v)) / (2 * h)
        N = Mdot - 2 * robot.coriolis_matrix(q, v)
        scale = max(1.0, np.abs(Mdot).max())
        np.testing.assert_allclose(N + N.T, 0.0, atol=1e-6 * scale)
        # And C q̇ + G is what RNEA gives at zero acceleration.
        np.testing.assert_allclose(
            robot.coriolis_matrix(q, v) @ v + robot.gravity(q) + robot.friction(v),
            robot.inverse_dynamics(q, v, np.zeros(robot.n)),
            atol=1e-9,
        )


@pytest.mark.parametrize("name", ["paper_2dof", "ur5", "panda", "kinova"])
def test_forward_dynamics_inverts_inverse_dynamics(name, rng):
    robot = nsmo.load_robot(name, viscous=0.3, coulomb=0.2)
    for _ in range(20):
        q = robot.random_configuration(rng)
        v, a = rng.uniform(-2, 2, robot.n), rng.uniform(-5, 5, robot.n)
        tau = robot.inverse_dynamics(q, v, a)
        np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), a, atol=1e-7)
        np.testing.assert_allclose(robot.mass_matrix(q) @ a + robot.nonlinear_effects(q, v), tau, atol=1e-8)


def _rk4_energy_drift(robot, q, v, duration, dt):
    zero = np.zeros(robot.n)

    def f(x):
        return np.concatenate([x[robot.n:], robot.forward_dynamics(x[: robot.n], x[robot.n:], zero)])

    def energy(x):
        return robot.kinetic_energy(x[: robot.n], x[robot.n:]) + robot.potential_energy(x[: robot.n])

    x = np.concatenate([q, v])
    e0 = energy(x)
    for _ in range(int(round(duration / dt))):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return abs(energy(x) - e0), e0


def test_passive_arm_conserves_energy():
    # Double pendulum with gravity (energy swaps between kinetic and potential), no friction.
    robot = nsmo.load_robot("double_pendulum", viscous=0.0, coulomb=0.0)
    drift, e0 = _rk4_energy_drift(robot, np.array([1.2, -0.5]), np.array([0.0, 2.0]), duration=3.0, dt=5e-4)
    assert drift < 1e-6 * max(1.0, abs(e0))
    # The paper arm without its viscous friction.
    robot = nsmo.load_robot("paper_2dof", viscous=0.0)
    drift, e0 = _rk4_energy_drift(robot, np.array([0.0, 0.3]), np.array([2.0, -3.0]), duration=3.0, dt=5e-4)
    assert drift < 1e-8 * e0


def test_friction_dissipates_energy():
    robot = nsmo.load_robot("paper_2dof", viscous=0.05)
    drift, e0 = _rk4_energy_drift(robot, np.zeros(2), np.array([2.0, -3.0]), duration=1.0, dt=1e-3)
    assert drift > 0.05 * e0


def test_frame_jacobian_matches_finite_difference(panda, rng):
    offset = np.array([0.01, -0.02, 0.05])
    for _ in range(5):
        q = panda.random_configuration(rng)
        J = panda.frame_jacobian(q, "panda_link5", offset)
        h = 1e-7
        Jfd = np.column_stack([
            (panda.frame_position(q + h * e, "panda_link5", offset) - panda.frame_position(q - h * e, "panda_link5", offset)) / (2 * h)
            for e in np.eye(panda.n)
        ])
        np.testing.assert_allclose(J, Jfd, atol=1e-6)


# --------------------------------------------------------------------------- prismatic joints


def test_prismatic_cart_pole_dynamics(tmp_path, rng):
    mc, mp, l, I = 1.5, 0.4, 0.6, 0.003
    path = tmp_path / "cart_pole.urdf"
    path.write_text(CART_POLE.format(mc=mc, mp=mp, l=l, I=I))
    with pytest.warns(nsmo.MissingMeshWarning, match="missing_pole.stl"):
        robot = Robot.from_urdf(path)
    assert robot.joint_names == ("slide", "hinge")
    assert robot.joint_types == ("prismatic", "continuous")
    assert robot.q_min[1] == -np.inf and robot.q_max[1] == np.inf
    np.testing.assert_allclose(robot.viscous, [0.7, 0.0])
    np.testing.assert_allclose(robot.coulomb, [0.1, 0.0])
    g = 9.81
    for _ in range(50):
        x, th = rng.uniform(-2, 2), rng.uniform(-10, 10)  # continuous joint: any angle
        q = np.array([x, th])
        M = np.array([[mc + mp, -mp * l * np.cos(th)], [-mp * l * np.cos(th), mp * l**2 + I]])
        np.testing.assert_allclose(robot.mass_matrix(q), M, atol=1e-12)
        np.testing.assert_allclose(robot.gravity(q), [0.0, mp * g * l * np.sin(th)], atol=1e-12)
        v = rng.uniform(-1, 1, 2)
        # Coriolis: d/dt(-mp l cos th) th' = mp l sin th th'^2 on the slide.
        np.testing.assert_allclose(robot.coriolis_matrix(q, v) @ v, [mp * l * np.sin(th) * v[1] ** 2, 0.0], atol=1e-12)


def test_default_end_effector_is_on_the_last_joint(tmp_path):
    """A URDF whose frames, in Pinocchio's order (by joint name), end with one on an earlier link (the FR3 franka-sim serves ends with
    link0's accelerometer): the default end effector is still the last frame on the last joint."""
    text = CART_POLE.format(mc=1, mp=1, l=0.5, I=0.01).replace(
        "</robot>", '  <link name="cart_sensor"/>\n  <joint name="sensor_joint" type="fixed"><parent link="cart"/>'
                    '<child link="cart_sensor"/></joint>\n</robot>')
    path = tmp_path / "cart_pole.urdf"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
        robot = Robot.from_urdf(path)
    assert [f.name for f in robot.model.frames][-1] == "cart_sensor"           # on the first joint, after the pole
    assert robot.end_effector == "pole"


# --------------------------------------------------------------------------- sidecar and options


def test_sidecar_and_keyword_override(tmp_path):
    path = tmp_path / "cart_pole.urdf"
    path.write_text(CART_POLE.format(mc=1, mp=1, l=0.5, I=0.01))
    (tmp_path / "cart_pole.toml").write_text(
        'name = "my_cart"\ngravity = [0, 0, -1.62]\nend_effector = "pole"\n'
        "armature = { hinge = 0.05 }\nviscous = [0.2, 0.3]\ncoulomb = 0.0\n"
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
        robot = Robot.from_urdf(path)
        np.testing.assert_allclose(robot.armature, [0.0, 0.05])
        np.testing.assert_allclose(robot.viscous, [0.2, 0.3])
        np.testing.assert_allclose(robot.coulomb, [0.0, 0.0])
        np.testing.assert_allclose(robot.gravity_vector, [0, 0, -1.62])
        assert robot.name == "my_cart" and robot.end_effector == "pole"
        # Armature lands on M's diagonal only.
        base = Robot.from_urdf(path, sidecar=False)
        np.testing.assert_allclose(robot.mass_matrix([0, 0.3]) - base.mass_matrix([0, 0.3]), np.diag([0, 0.05]), atol=1e-14)
        robot = Robot.from_urdf(path, viscous={"slide": 1.0})
        # A keyword replaces the sidecar's value; in table form, unnamed joints keep the URDF damping (0).
        np.testing.assert_allclose(robot.viscous, [1.0, 0.0])
        # The sidecar's 2-joint list no longer fits once a joint is locked: that is an error naming it.
        with pytest.raises(nsmo.ConfigError, match=r"cart_pole.toml: key 'viscous' = \[0.2, 0.3\]: expected .* list of 1"):
            Robot.from_urdf(path, joints=["hinge"])
        robot = Robot.from_urdf(path, joints=["hinge"], locked={"slide": 0.5}, viscous=0.0)
        assert robot.n == 1 and robot.joint_names == ("hinge",)


def test_locked_joint_keeps_kinematics(ur5, rng):
    reduced = nsmo.load_robot("ur5", joints=["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint"],
                              locked={"wrist_1_joint": 0.4, "wrist_2_joint": -0.3})
    assert reduced.n == 3
    q = rng.uniform(-1, 1, 3)
    full_q = np.concatenate([q, [0.4, -0.3, 0.0]])
    np.testing.assert_allclose(reduced.frame_position(q, "tool0"), ur5.frame_position(full_q, "tool0"), atol=1e-12)


# --------------------------------------------------------------------------- bad input


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_missing_file():
    with pytest.raises(nsmo.UrdfError, match="no_such.urdf: file not found"):
        Robot.from_urdf("no_such.urdf")


def test_malformed_xml(tmp_path):
    p = _write(tmp_path, "bad.urdf", "<robot name='x'><link name='a'></robot>")
    with pytest.raises(nsmo.UrdfError, match=r"bad.urdf: malformed XML"):
        Robot.from_urdf(p)


def test_no_movable_joint(tmp_path):
    p = _write(tmp_path, "fixed.urdf", """<robot name="f"><link name="a"/><link name="b"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>""")
    with pytest.raises(nsmo.UrdfError, match="fixed.urdf: has no movable joint"):
        Robot.from_urdf(p)


def test_floating_base_refused(tmp_path):
    p = _write(tmp_path, "float.urdf", """<robot name="f"><link name="world"/><link name="base"/>
      <link name="l1"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
      <joint name="free" type="floating"><parent link="world"/><child link="base"/></joint>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>""")
    with pytest.raises(nsmo.UrdfError, match="joint 'free' is of type 'floating'.*fixed-base"):
        Robot.from_urdf(p)


def test_a_path_object_loads_like_its_string(tmp_path):
    """``load_robot`` takes a ``pathlib.Path`` as it takes the string (it once raised AttributeError), and anything
    else that is no name is a named error."""
    path = tmp_path / "cart_pole.urdf"
    path.write_text(CART_POLE.format(mc=1, mp=1, l=0.5, I=0.01))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
        robot = nsmo.load_robot(path)
    assert robot.joint_names == ("slide", "hinge")
    with pytest.raises(nsmo.UnknownNameError, match="unknown robot '3'"):
        nsmo.load_robot(3)


def test_unknown_joint_and_frame():
    with pytest.raises(nsmo.UnknownNameError, match="unknown joint 'elbow'.*elbow_joint"):
        nsmo.load_robot("ur5", joints=["elbow"])
    with pytest.raises(nsmo.UnknownNameError, match="unknown frame 'hand'"):
        nsmo.load_robot("ur5", end_effector="hand")
    robot = nsmo.load_robot("paper_2dof")
    with pytest.raises(nsmo.UnknownNameError, match="unknown frame 'nope'.*end_effector"):
        robot.frame_position(np.zeros(2), "nope")
    with pytest.raises(nsmo.UnknownNameError, match="unknown robot 'ur55'.*ur5"):
        nsmo.load_robot("ur55")


@pytest.mark.parametrize(
    "toml, match",
    [
        ("armatur = 0.1\n", r"cart_pole.toml: key 'armatur' = 0.1: expected one of the sidecar keys"),
        ("armature = -0.1\n", r"cart_pole.toml: key 'armature' = -0.1: expected a finite non-negative number"),
        ("viscous = { hinge = -2 }\n", r"cart_pole.toml: key 'viscous.hinge' = -2"),
        ("coulomb = [0.1]\n", r"cart_pole.toml: key 'coulomb' = \[0.1\]: expected a number, a list of 2"),
        ("gravity = [0, 1]\n", r"cart_pole.toml: key 'gravity'"),
        ("armature = 'big'\n", r"cart_pole.toml: key 'armature' = 'big'"),
        ("armature = = 1\n", r"cart_pole.toml: key '<file>'.*valid TOML"),
    ],
)
def test_bad_sidecar(tmp_path, toml, match):
    p = _write(tmp_path, "cart_pole.urdf", CART_POLE.format(mc=1, mp=1, l=0.5, I=0.01))
    _write(tmp_path, "cart_pole.toml", toml)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", nsmo.MissingMeshWarning)
        with pytest.raises(nsmo.ConfigError, match=match):
            Robot.from_urdf(p)


def test_negative_keyword_parameter():
    with pytest.raises(nsmo.ConfigError, match=r"argument: key 'armature\[1\]' = -1.0"):
        nsmo.load_robot("paper_2dof", armature=[0.1, -1.0])


@pytest.mark.parametrize(
    "q, match",
    [
        (np.zeros(3), r"q: expected shape \(2,\), got shape \(3,\)"),
        (np.zeros((2, 1)), r"q: expected shape \(2,\)"),
        (np.array([0.0, np.nan]), r"q: contains NaN or inf at index \[1\]"),
        (np.array([np.inf, 0.0]), r"q: contains NaN or inf at index \[0\]"),
        ("ab", r"q: expected a numeric vector of length 2"),
    ],
)
def test_bad_arrays(paper_arm, q, match):
    with pytest.raises(nsmo.InputError, match=match):
        paper_arm.mass_matrix(q)
    with pytest.raises(nsmo.InputError, match=match.replace("q:", "tau:")):
        paper_arm.forward_dynamics(np.zeros(2), np.zeros(2), q)


def test_bad_array_does_not_touch_state(paper_arm):
    before = paper_arm.mass_matrix([0.1, 0.2])
    with pytest.raises(nsmo.InputError):
        paper_arm.coriolis_matrix([0.1, 0.2], [np.nan, 0])
    np.testing.assert_array_equal(paper_arm.mass_matrix([0.1, 0.2]), before)


def test_all_errors_share_base_class():
    for cls in (nsmo.UrdfError, nsmo.ConfigError, nsmo.UnknownNameError, nsmo.InputError, nsmo.DesignError):
        assert issubclass(cls, nsmo.NsmoError)




def test_a_missing_mesh_warns_once_per_file_whatever_the_path(tmp_path, monkeypatch):
    """Loaded by a relative path and then by the absolute one (as a scenario written by new-scenario does), a URDF with a
    missing mesh warns once."""
    import warnings

    path = tmp_path / "cp_once.urdf"
    path.write_text(CART_POLE.format(mc=1.5, mp=0.4, l=0.6, I=0.003))
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        Robot.from_urdf("cp_once.urdf")
        Robot.from_urdf(str(path))
        Robot.from_urdf(str(tmp_path / "." / "cp_once.urdf"))
    assert len([w for w in seen if issubclass(w.category, nsmo.MissingMeshWarning)]) == 1
