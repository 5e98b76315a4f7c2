"""Identification: the regressor is the model, base parameters, consistent estimates, payload, excitation, export;
end to end on a simulated UR5 whose plant differs from its URDF (heavier links, payload, rotor inertia, friction)."""

import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import nsmo
from nsmo.identify import (
    base_parameters,
    identify,
    pseudo_inertia,
    regressor,
    samples_from_log,
    standard_parameters,
)
from nsmo.identify.excite import excite, sinusoid_condition
from nsmo.identify.export import write_model

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("identification_bench", ROOT / "benchmarks" / "identification.py")
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


@pytest.mark.parametrize("name", ["paper_2dof", "ur5"])
def test_the_regressor_is_the_model(name, rng):
    """Y(q, q̇, q̈) π = M q̈ + C q̇ + G + F (eq. 1), rotor inertia and Coulomb friction included."""
    robot = nsmo.load_robot(name, coulomb=0.7, viscous=0.3) if name == "ur5" else nsmo.load_robot(name)
    pi = standard_parameters(robot)
    for _ in range(5):
        q, v, a = robot.random_configuration(rng), rng.normal(size=robot.n), rng.normal(size=robot.n)
        np.testing.assert_allclose(regressor(robot, q, v, a) @ pi, robot.inverse_dynamics(q, v, a), atol=1e-10)


def test_base_parameters_reproduce_the_torques_and_name_the_unidentifiable(paper_arm, rng):
    base = base_parameters(paper_arm)
    assert base.rank < len(base.names)
    names = [base.names[i] for i in base.unidentifiable]
    assert "link1.m" in names                      # a horizontal arm's first link mass changes no torque
    pi = standard_parameters(paper_arm) * rng.uniform(0.5, 1.5, len(base.names))
    for _ in range(5):
        q, v, a = paper_arm.random_configuration(rng), rng.normal(size=2), rng.normal(size=2)
        Y = regressor(paper_arm, q, v, a)
        np.testing.assert_allclose(Y[:, base.independent] @ (base.P @ pi), Y @ pi, atol=1e-10)
    assert any(" + " in c or " - " in c for c in base.combinations())


def test_pseudo_inertia_is_pinocchios(ur5):
    for j in range(1, ur5.model.njoints):
        p = ur5.model.inertias[j].toDynamicParameters()
        np.testing.assert_allclose(pseudo_inertia(p), pin.PseudoInertia.FromDynamicParameters(p).toMatrix(), atol=1e-14)


@pytest.fixture(scope="module")
def pipeline():
    return bench.run(quick=True)


def test_end_to_end_on_a_plant_that_differs_from_the_urdf(pipeline):
    e = pipeline["excitation"]
    assert e["sinusoid_condition_number"] >= 5 * e["condition_number"]
    for method in ("ols", "wls", "consistent"):
        r = pipeline["methods"][method]
        ok = [ratio <= 0.05 or rms <= 0.1 for ratio, rms in zip(r["ratio"], r["validation_rms_identified"])]
        assert all(ok), (method, r["ratio"])
        assert max(r["validation_rms_nominal"]) > 5.0          # the nominal model is far off
    assert min(pipeline["methods"]["consistent"]["pseudo_inertia_min_eig"]) >= -1e-9
    assert min(pipeline["methods"]["ols"]["pseudo_inertia_min_eig"]) < 0      # unconstrained LS is not physical here
    p = pipeline["payload"]
    assert p["mass_error_pct"] <= 2.0 and p["com_error_mm"] <= 5.0


def _excitation_log(robot, tmp_path, duration=8.0, frozen=None):
    traj, _ = excite(robot, duration, harmonics=4, q0=np.array(bench.POSE), iterations=8)
    if frozen is not None:                           # a joint held still: the data cannot see its parameters
        traj.a[frozen] = 0.0
        traj.b[frozen] = 0.0
    return bench.simulate(robot, traj, "e", tmp_path)


def test_a_log_that_does_not_move_a_joint_is_refused(ur5, tmp_path):
    log = _excitation_log(ur5, tmp_path, frozen=2)
    with pytest.raises(nsmo.IdentificationError, match=r"the data excites only \d+ of the \d+ base parameters: "
                                                       r"run a longer or richer excitation"):
        identify(ur5, samples_from_log(log), method="ols")


def test_the_identified_model_loads_and_predicts_as_identified(ur5, tmp_path):
    log = _excitation_log(ur5, tmp_path)
    S = samples_from_log(log)
    ident = identify(ur5, S, method="consistent")
    urdf, side = write_model(ur5, ident, tmp_path, "ur5_id")
    loaded = nsmo.Robot.from_urdf(urdf)
    assert loaded.joint_names == ur5.joint_names and loaded.end_effector == "tool0"
    n = ur5.n
    no_offset = ident.pi.copy()
    no_offset[13 * n:] = 0.0
    for k in range(0, len(S), 97):
        np.testing.assert_allclose(regressor(loaded, S.q[k], S.v[k], S.a[k]) @ standard_parameters(loaded),
                                   regressor(ur5, S.q[k], S.v[k], S.a[k]) @ no_offset, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(loaded.coulomb, ident.pi[12 * n:13 * n], rtol=1e-12)


def test_excitation_starts_and_ends_at_rest_within_limits(ur5):
    q0 = np.array(bench.POSE)
    traj, cond = excite(ur5, 10.0, harmonics=4, q0=q0, max_excursion=0.5, iterations=5)
    q, v, a = traj.sample(np.array([0.0, 10.0]))
    np.testing.assert_allclose(q, [q0, q0], atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(a, 0.0, atol=1e-12)
    qq, vv, _ = traj.sample(np.linspace(0, 10, 2001))
    assert np.abs(qq - q0).max() <= 0.5 * 1.01 and np.all(np.abs(vv) <= ur5.v_max)
    assert cond < sinusoid_condition(ur5, 10.0, q0=q0, max_excursion=0.5) / 5


def test_payload_sidecar_key(tmp_path):
    import shutil

    from nsmo.model.catalog import bundled_urdf_dir

    shutil.copy(bundled_urdf_dir() / "paper_2dof.urdf", tmp_path / "arm.urdf")
    base = (bundled_urdf_dir() / "paper_2dof.toml").read_text()
    (tmp_path / "arm.toml").write_text(base + '\npayload = { frame = "link2", mass = 0.5, com = [0.2, 0, 0] }\n')
    arm = nsmo.Robot.from_urdf(tmp_path / "arm.urdf")
    plain = nsmo.load_robot("paper_2dof")
    q = np.array([0.0, 0.0])
    # 0.5 kg at 0.2 m beyond link2's frame adds m (l1 + 0.2)² to M11 at q = 0 (link2's frame at l1 = 0.25 m)
    dM = arm.mass_matrix(q) - plain.mass_matrix(q)
    assert dM[0, 0] == pytest.approx(0.5 * (0.25 + 0.2) ** 2, rel=1e-9)
    assert dM[1, 1] == pytest.approx(0.5 * 0.2**2, rel=1e-9)
    (tmp_path / "arm.toml").write_text(base + '\npayload = { frame = "nope", mass = 0.5 }\n')
    with pytest.raises(nsmo.UnknownNameError, match="unknown frame 'nope'"):
        nsmo.Robot.from_urdf(tmp_path / "arm.urdf")
    (tmp_path / "arm.toml").write_text(base + '\npayload = { frame = "link2", mass = -1 }\n')
    with pytest.raises(nsmo.ConfigError, match="payload.mass"):
        nsmo.Robot.from_urdf(tmp_path / "arm.urdf")




def test_unphysical_estimates_and_absent_payloads_write_nothing(ur5, tmp_path):
    """Issue 26 item 6: `identify --method ols|wls` wrote a URDF that Robot.from_urdf refuses, and --payload on a log
    that shows no payload wrote a 0.1 g load. Both are refused now with the reason, and nothing is written."""
    from nsmo.cli import main
    from nsmo.io import write_csv

    log = _excitation_log(ur5, tmp_path)
    csv = write_csv(log, tmp_path / "excite.csv")
    for method in ("ols", "wls"):
        assert main(["identify", str(csv), "--robot", "ur5", "--method", method, "--out", str(tmp_path / method)]) == 2
        assert not (tmp_path / method).exists()
    S = samples_from_log(log)
    with pytest.raises(nsmo.IdentificationError, match=r"the ols estimate is not a physical robot .*--method consistent"):
        write_model(ur5, identify(ur5, S, method="ols"), tmp_path, "x")
    assert not (tmp_path / "x.urdf").exists()
    # the model already carries everything the plant has (its payload too): no load is left to find on tool0
    full = bench.known_arm(ur5).modified(payload=bench.PAYLOAD)
    none = identify(full, S, payload="tool0")
    assert none.robot is None and any("show no payload on tool0" in n for n in none.notes)
    with pytest.raises(nsmo.IdentificationError, match=r"show no payload on tool0.*nothing was written$"):
        write_model(full, none, tmp_path, "p")


def _friction_samples(robot, rng, mu, dFs, v_s, m=3000):
    """Random states of the model with friction that grows with the carried torque (μ, on the rigid-body torque)
    and static friction ΔF_s above Coulomb's (a Stribeck term at v_s) added to its torque."""
    from nsmo.identify.data import Samples
    from nsmo.identify.fit import stack_samples

    n = robot.n
    q = rng.uniform(-1, 1, (m, n))
    v = rng.normal(0, 0.3, (m, n)) * rng.choice([0.05, 1.0], (m, n))        # many slow samples, as reversals give
    a = rng.normal(0, 1, (m, n))
    base = Samples(q, v, a, np.zeros((m, n)), np.arange(m) * 1e-3, "model", 20.0, 1)
    Y, _ = stack_samples(robot, [base])
    tau = (Y @ standard_parameters(robot)).reshape(m, n)
    s = np.tanh(v / robot.coulomb_velocity)
    tau = tau + mu * np.abs(tau) * s + dFs * np.exp(-(v / v_s) ** 2) * s
    return Samples(q, v, a, tau, base.t, "model with load friction", 20.0, 1)


def test_load_dependent_and_stribeck_friction_are_found(ur5, rng):
    mu, dFs = np.array([0.05, 0.08, 0.05, 0.02, 0.0, 0.03]), np.array([2.0, 3.0, 1.0, 0.5, 0.5, 0.0])
    S = _friction_samples(ur5, rng, mu, dFs, 0.02)
    r = identify(ur5, [S], method="wls", load_friction=True, stribeck_velocity=0.02)
    np.testing.assert_allclose(r.load_friction, mu, atol=0.01)           # the regressor reads |τ| measured
    np.testing.assert_allclose(r.stribeck, dFs, atol=0.1)
    assert r.beta_names[-1] == "wrist_3_joint.stribeck" and len(r.beta_names) == len(r.beta)
    plain = identify(ur5, [S], method="wls")
    assert (r.rms_identified < 0.2 * plain.rms_identified).all()         # what the two terms buy here
    c = identify(ur5, [S], method="consistent", load_friction=True, stribeck_velocity=0.02)
    assert (c.load_friction >= 0).all() and (c.stribeck >= 0).all()
    np.testing.assert_allclose(c.load_friction, mu, atol=0.02)
    with pytest.raises(nsmo.InputError, match="stribeck"):
        identify(ur5, [S], payload="tool0", stribeck_velocity=0.02)


def test_each_joints_coulomb_smoothing_is_chosen_from_the_data(ur5, rng, tmp_path):
    """A plant whose joints reach their Coulomb level at other speeds than the model's v_c = 0.01 rad/s (sharper on
    three joints, smoother on two; 0.01 N m of noise): ``coulomb_velocity="auto"`` finds each joint's, the fit with
    them leaves the noise where the model's v_c leaves 15–33 % of the nominal error, and the identified model
    carries them into its sidecar."""
    from nsmo.identify.data import Samples
    from nsmo.identify.fit import fit_coulomb_velocity, stack_samples
    from nsmo.identify.regressor import with_coulomb_velocity

    truth = np.array([0.002, 0.02, 0.005, 0.01, 0.003, 0.05])
    plant = ur5.modified(coulomb=[3.0, 3.0, 2.0, 1.0, 1.0, 1.0], coulomb_velocity=truth)
    m, n = 3000, ur5.n
    q = rng.uniform(-1, 1, (m, n))
    v = rng.normal(0, 0.3, (m, n)) * rng.choice([0.02, 1.0], (m, n))        # many slow samples, as reversals give
    a = rng.normal(0, 1, (m, n))
    S = Samples(q, v, a, np.zeros((m, n)), np.arange(m) * 1e-3, "model", 20.0, 1)
    Y, _ = stack_samples(plant, [S])
    S.tau = (Y @ standard_parameters(plant)).reshape(m, n) + rng.normal(0, 0.01, (m, n))
    np.testing.assert_array_equal(fit_coulomb_velocity(ur5, [S]), truth)
    Y0, _ = stack_samples(ur5, [S])                     # the Coulomb columns replaced = the plant's regressor
    np.testing.assert_allclose(with_coulomb_velocity(Y0, [S], truth), Y, rtol=0, atol=1e-12)
    auto = identify(ur5, [S], method="consistent", coulomb_velocity="auto")
    fixed = identify(ur5, [S], method="consistent")
    np.testing.assert_array_equal(auto.coulomb_velocity, truth)
    np.testing.assert_array_equal(auto.robot.coulomb_velocity, truth)
    assert np.all(auto.rms_identified < 0.015)                               # about the noise
    assert np.all((fixed.rms_identified / fixed.rms_nominal)[[0, 1, 2, 4, 5]] > 0.1)   # the model's v_c cannot
    assert fixed.rms_identified[3] < 0.015 and auto.notes[0].startswith("Coulomb smoothing v_c chosen per joint")
    np.testing.assert_allclose(auto.robot.coulomb, plant.coulomb, rtol=1e-3)
    urdf, _ = write_model(ur5, auto, tmp_path, "ur5_identified")
    np.testing.assert_array_equal(nsmo.load_robot(str(urdf)).coulomb_velocity, truth)
    with pytest.raises(nsmo.InputError, match="coulomb_velocity"):
        identify(ur5, [S], coulomb_velocity="fast")
    with pytest.raises(nsmo.ConfigError, match="coulomb_velocity"):
        identify(ur5, [S], coulomb_velocity=[0.01, 0.02])


def _stick_slip_log(robot, lead, vc, Fc, rng, duration=12.0, rate=1000.0, noise=0.01):
    """A log of smooth multi-sine motion (four sines per joint) of a plant whose Coulomb friction follows the
    stick–slip law F_c sat((q̇ + T_s q̈)/v_c), q̈ the forward difference of the logged velocity (as MuJoCo's
    frictionloss; nsmo.identify.regressor), its rigid bodies, rotor inertia and viscous friction the model's."""
    from nsmo.io import JointLog

    n = robot.n
    t = np.arange(int(duration * rate)) / rate
    w, A, ph = rng.uniform(0.9, 3.8, (4, n)), rng.uniform(0.1, 0.3, (4, n)), rng.uniform(0, 2 * np.pi, (4, n))
    arg = w[:, None, :] * t[None, :, None] + ph[:, None, :]
    q = np.array([0.3, -1.2, 1.3, -1.5, -1.4, 0.2]) + (A[:, None] * np.sin(arg)).sum(0)
    v = (A[:, None] * w[:, None] * np.cos(arg)).sum(0)
    a = -(A[:, None] * w[:, None] ** 2 * np.sin(arg)).sum(0)
    rigid = robot.modified(coulomb=0.0)
    tau = np.array([rigid.inverse_dynamics(q[k], v[k], a[k]) for k in range(len(t))])
    a_log = np.vstack([np.diff(v, axis=0) * rate, np.zeros((1, n))])
    a_log[-1] = a_log[-2]
    tau += Fc * np.clip((v + lead * a_log) / vc, -1.0, 1.0) + rng.normal(0, noise, tau.shape)
    return JointLog(t, q, robot.joint_names, tau=tau, v=v, source="stick-slip plant")


def test_each_joints_stick_slip_friction_is_found_from_a_log(ur5, rng, tmp_path):
    """A plant whose friction sticks (F_c sat((q̇ + T_s q̈)/v_c), another lead T_s and velocity v_c on every joint,
    0.01 N m of noise): ``stick_lead="auto"`` with ``coulomb_velocity="auto"`` finds each joint's pair on the grid
    and predicts the torque to the noise, where the best tanh law leaves 4-17 % of the nominal error; the identified
    robot model keeps tanh(q̇/v_c) with the found v_c, and the report gives both ratios. A log without velocity
    columns, a bad lead or a payload fit with it is refused by name."""
    import dataclasses

    from nsmo.identify.fit import STICK_VELOCITIES
    from nsmo.report.identification import write_identification

    lead = np.array([0.01, 0.005, 0.0, 0.015, 0.0025, 0.01])
    vc = np.array(STICK_VELOCITIES)[[8, 3, 5, 10, 6, 12]]
    Fc = np.array([3.0, 3.0, 2.0, 1.0, 1.0, 1.0])
    S = samples_from_log(_stick_slip_log(ur5, lead, vc, Fc, rng))
    stick = identify(ur5, [S], coulomb_velocity="auto", stick_lead="auto", offsets=False)
    np.testing.assert_array_equal(stick.stick_lead, lead)
    np.testing.assert_array_equal(stick.coulomb_velocity, vc)
    np.testing.assert_array_equal(stick.robot.coulomb_velocity, vc)
    np.testing.assert_allclose(stick.robot.coulomb, Fc, rtol=0.01)
    assert np.all(stick.rms_identified < 0.01), stick.rms_identified            # about the noise
    tanh = identify(ur5, [S], method="wls", coulomb_velocity="auto", offsets=False)
    ratio = tanh.rms_identified / tanh.rms_nominal
    assert np.all(ratio > 0.02) and np.all(tanh.rms_identified > 5 * stick.rms_identified), ratio
    fixed = identify(ur5, [S], coulomb_velocity=vc, stick_lead=lead, offsets=False)   # given: no search, same fit
    np.testing.assert_allclose(fixed.pi, stick.pi, rtol=0, atol=1e-9)
    report = write_identification(ur5, stick, [S], tmp_path / "id", validation=[S])
    assert report["friction"] == {"law": "stick-slip", "coulomb_velocity": vc.tolist(), "stick_lead": lead.tolist()}
    np.testing.assert_allclose(report["validation"]["ratio"], stick.rms_identified / stick.rms_nominal, rtol=1e-9)
    assert np.all(np.array(report["validation"]["ratio_robot_model"]) > 2 * np.array(report["validation"]["ratio"]))
    assert nsmo.load_robot(str(tmp_path / "id" / report["files"]["urdf"])).coulomb_velocity.tolist() == vc.tolist()
    no_v = samples_from_log(dataclasses.replace(_stick_slip_log(ur5, lead, vc, Fc, rng, duration=4.0), v=None))
    with pytest.raises(nsmo.LogError, match=r"stick-slip plant.*velocity columns"):
        identify(ur5, [no_v], method="wls", stick_lead=0.01)
    for bad in ("fast", -0.01, [0.01] * 2, np.nan):
        with pytest.raises(nsmo.InputError, match="stick_lead"):
            identify(ur5, [S], method="wls", stick_lead=bad)
    with pytest.raises(nsmo.InputError, match="stick_lead"):
        identify(ur5, [S], payload="tool0", stick_lead=0.01)
