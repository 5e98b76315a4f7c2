"""Scenario files: bundled ones load; bad files are refused with the file, key and value."""


import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nsmo
from nsmo.sim import bundled_scenarios, load_scenario
from _shared import GOOD, write


def test_bundled_scenarios_load():
    names = bundled_scenarios()
    assert {"paper-2dof", "panda-rope-ball", "generic-rope-ball"} <= set(names)
    sc = load_scenario("paper-2dof")
    assert sc.robot.n == 2 and len(sc.events) == 5
    assert [e.kind for e in sc.events] == ["rope", "ball", "ball", "rope", "ball"]
    q, v, a = sc.reference(1.0)
    np.testing.assert_allclose(q, [1.5 * np.sin(np.pi / 5), 5 * np.sin(np.pi / 12)])
    assert load_scenario("panda-rope-ball").robot.n == 7


def test_generic_scenario_on_another_robot():
    for robot, n in (("ur5", 6), ("panda", 7), ("kinova", 6)):
        sc = load_scenario("generic-rope-ball", robot=robot)
        assert sc.robot.n == n
        ball = [e for e in sc.events if e.kind == "ball"][0]
        assert ball.frame == sc.robot.link_names[n // 2]   # "@link:mid"
    # A robot-specific scenario names what does not fit.
    with pytest.raises(nsmo.ConfigError, match=r"panda-rope-ball.toml: key 'reference.amplitude'.*list of 6"):
        load_scenario("panda-rope-ball", robot="ur5")


def test_waypoint_reference(tmp_path):
    p = write(tmp_path, GOOD.replace('[reference]\namplitude = [0.5, 0.5]\nomega = [1.0, 1.0]',
                                     '[reference]\nkind = "waypoints"\ntimes = [0.0, 1.0]\npositions = [[0, 0], [1, -1]]'))
    sc = load_scenario(p)
    q, v, a = sc.reference(0.5)
    np.testing.assert_allclose(q, [0.5, -0.5])
    np.testing.assert_allclose(v, [1.875, -1.875])    # quintic: peak speed 15/8 per unit
    np.testing.assert_allclose(sc.reference(1.0)[1], 0.0)
    # Sampled for a whole run at once: held at the ends, the same values as one time at a time.
    t = np.array([-0.5, 0.0, 0.25, 0.5, 1.0, 3.0])
    Q, V, A = sc.reference.sample(t)
    np.testing.assert_allclose(Q[[0, 1]], 0.0)
    np.testing.assert_allclose(Q[[4, 5]], [[1.0, -1.0]] * 2)
    np.testing.assert_allclose(V[[0, 5]], 0.0)
    np.testing.assert_allclose(A[[0, 5]], 0.0)
    # Inside the segment, the quintic s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ (T = 1 s) at τ = 0.25: s = 0.103515625,
    # ṡ = 30τ² − 60τ³ + 30τ⁴ = 1.0546875, s̈ = 60τ − 180τ² + 120τ³ = 5.625; joint 2 goes the other way.
    np.testing.assert_allclose([Q[2], V[2], A[2]], [[0.103515625, -0.103515625], [1.0546875, -1.0546875],
                                                   [5.625, -5.625]], rtol=1e-12)
    np.testing.assert_allclose(A[3], [0.0, 0.0], atol=1e-12)          # the inflection at τ = 0.5


@pytest.mark.parametrize("edit, match", [
    (("duration = 2.0", "duraton = 2.0"), r"s.toml: key 'duraton' = 2.0: expected one of the keys"),
    (("duration = 2.0", 'duration = "long"'), r"key 'duration' = 'long': expected a positive number"),
    (('robot = "paper_2dof"', 'robot = "paper_3dof"'), r"key 'robot' = 'paper_3dof': expected a robot name"),
    (("torque = [2.0, 0.0]", "torque = [2.0]"), r"key 'events\[0\].torque' = \[2.0\]: expected a number or a list of 2"),
    (('kind = "torque"', 'kind = "laser"'), r"key 'events\[0\].kind' = 'laser'"),
    (("strategy = 1", "strategy = 4"), r"key 'protection.strategy' = 4"),
    (("tau_s = [0.9, 1.9]", "tau_s = [0.9, -1.9]"), r"key 'protection.tau_s'"),
    (("tau_s = [0.9, 1.9]", "tau_s = 0"), r"s.toml: key 'protection.tau_s' = \[0.0, 0.0\]: expected positive"),
    (("tau_s = [0.9, 1.9]", "tau_s = [0.9, 1.9]\nhysteresis = 1.5"), r"s.toml: key 'protection.hysteresis' = 1.5"),
    (("end = 0.7", "end = 0.2"), r"key 'events\[0\].end' = 0.2: expected a time after start"),
])
def test_bad_scenarios(tmp_path, edit, match):
    p = write(tmp_path, GOOD.replace(*edit))
    with pytest.raises(nsmo.NsmoError, match=match):
        load_scenario(p)


def test_negative_rope_stiffness(tmp_path):
    text = GOOD + '\n[[events]]\nname = "r"\nkind = "rope"\nstart = 1.0\nend = 1.5\nstiffness = -10.0\n'
    with pytest.raises(nsmo.ConfigError, match=r"s.toml: key 'events\[1\].stiffness' = -10.0: expected a non-negative number"):
        load_scenario(write(tmp_path, text))


def test_unknown_scenario_name_and_frame(tmp_path):
    with pytest.raises(nsmo.UnknownNameError, match="unknown scenario 'paper-3dof'.*paper-2dof"):
        load_scenario("paper-3dof")
    text = GOOD + '\n[[events]]\nname = "r"\nkind = "rope"\nstart = 1.0\nend = 1.5\nframe = "hand"\n'
    with pytest.raises(nsmo.UnknownNameError, match="unknown frame 'hand'.*events\\[1\\].frame"):
        load_scenario(write(tmp_path, text))


PLANT = GOOD.replace('name = "tiny"', 'name = "tiny-plant"') + """
[plant]
mass_scale = [1.2, 1.1]
armature = [0.5, 0.3]
coulomb = 0.1
payload = { frame = "link2", mass = 0.2, com = [0.2, 0.0, 0.0] }
"""


def test_plant_table_makes_the_simulated_arm_differ_from_the_model(tmp_path):
    from nsmo.report.metrics import scenario_metrics
    from nsmo.sim import run_scenario

    sc = load_scenario(write(tmp_path, PLANT))
    nominal, true = sc.robot, sc.true_robot
    q = np.array([0.3, -0.4])
    assert true is not nominal and true.payload["mass"] == 0.2
    np.testing.assert_allclose(true.armature, [0.5, 0.3])
    # the rotor inertia replaces the model's; heavier links and the payload add to M
    dM = true.mass_matrix(q) - nominal.mass_matrix(q)
    assert np.all(np.diag(dM) > np.array([0.5, 0.3]) - nominal.armature + 0.2 * 0.2**2)
    log = run_scenario(sc, protected=False)
    S = log.signals
    quiet = (S["t"] > 0.3) & (S["t"] < 0.5)                    # before the push: only the model error acts
    assert np.abs(S["tau_d"][quiet]).max() > 0.05                # the logged truth includes the model error ...
    err = np.sqrt(((S["tau_d_hat"] - S["tau_d"])[quiet] ** 2).mean())
    assert err < 0.2 * np.sqrt((S["tau_d"][quiet] ** 2).mean())  # ... and the observer reconstructs it
    m = scenario_metrics(sc, log, log, np.array([0.9, 1.9]))
    assert m["plant"]["mass_scale"] == [1.2, 1.1] and m["plant"]["coulomb"] == [0.1, 0.1]


@pytest.mark.parametrize("line, match", [
    ("mass_scale = -1", r"'plant.mass_scale' = -1"),
    ("com_shift = [0.1, 0.2]", r"'plant.com_shift' = \[0.1, 0.2\]: expected a 3-vector"),
    ("colour = 1", r"'plant.colour'"),
    ('payload = { frame = "nope", mass = 1 }', r"key 'plant.payload.frame' = 'nope': expected a frame of"),
    ('urdf = "missing.urdf"', r"missing.urdf"),
])
def test_bad_plant_table_is_named(tmp_path, line, match):
    with pytest.raises(nsmo.NsmoError, match=match):
        load_scenario(write(tmp_path, GOOD + "\n[plant]\n" + line + "\n"))


def test_trajectory_and_fourier_references(tmp_path):
    from nsmo.identify.excite import FourierTrajectory, write_trajectory

    tr = FourierTrajectory(np.array([[0.3, -0.3], [0.2, -0.2]]), np.array([[0.2, -0.1], [0.0, 0.0]]),
                           np.array([0.1, 0.05]), 4.0)
    write_trajectory(tr, ("joint1", "joint2"), tmp_path / "traj.csv")
    text = GOOD.replace("[reference]\namplitude = [0.5, 0.5]\nomega = [1.0, 1.0]",
                        '[reference]\nkind = "trajectory"\nfile = "traj.csv"')
    sc = load_scenario(write(tmp_path, text))
    t = np.linspace(0.0, 4.0, 41)
    for got, want in zip(sc.reference.sample(t), tr.sample(t)):
        np.testing.assert_allclose(got, want, atol=1e-9)
    q, v, a = sc.reference.sample(np.array([5.0]))               # held at rest after the end
    np.testing.assert_allclose(q[0], tr.sample(np.array([4.0]))[0][0], atol=1e-12)
    assert not v.any() and not a.any()
    fourier = GOOD.replace("[reference]\namplitude = [0.5, 0.5]\nomega = [1.0, 1.0]",
                           '[reference]\nkind = "fourier"\nperiod = 4.0\na = [[0.3, -0.3], [0.2, -0.2]]\n'
                           'b = [[0.2, -0.1], [0.0, 0.0]]\noffset = [0.1, 0.05]')
    sc2 = load_scenario(write(tmp_path, fourier, "f.toml"))
    np.testing.assert_allclose(sc2.reference.sample(t)[0], tr.sample(t)[0], atol=1e-12)
    with pytest.raises(nsmo.ConfigError, match="reference.file"):
        load_scenario(write(tmp_path, text.replace("traj.csv", "nope.csv"), "g.toml"))


@pytest.mark.parametrize("edit, match", [
    (("duration = 2.0", "duration = 0.004"), r"'duration' = 0.004: expected a finite duration of at least 10 control"),
    (("duration = 2.0", "duration = 1e9"), r"'duration' = 1000000000.0: expected at most 1e\+07 control periods"),
    (("duration = 2.0", "duration = 2.0\nencoder_counts = 0.5"), r"'encoder_counts' = 0.5: expected at least 4"),
    (("duration = 2.0", "duration = 2.0\nq0 = [100.0, 0.0]"), r"'q0' = 100.0: expected positions within joint 'joint1'"),
    (("amplitude = [0.5, 0.5]", "amplitude = [4.0, 0.5]"), r"'reference' = .*joint 'joint1''s limits \[-3.14159, 3.14159\] at t"),
])
def test_runs_the_simulation_cannot_do_are_refused(tmp_path, edit, match):
    with pytest.raises(nsmo.ConfigError, match=match):
        load_scenario(write(tmp_path, GOOD.replace(*edit)))


def test_a_scenario_that_is_not_utf8_is_named(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_bytes(b'name = "\xff\xfe"\n')
    with pytest.raises(nsmo.ConfigError, match=r"bad.toml: key '<file>'.*valid UTF-8 TOML"):
        load_scenario(p)


BULLET = """
[[events]]
name = "bullet"
kind = "ball"
start = 1.0
frame = "link2"
direction = [0.0, 1.0, 0.0]
speed = {speed}
mass = {mass}
{extra}
"""


@pytest.mark.parametrize("speed, mass, extra", [(100.0, 0.5, ""), (400.0, 0.5, ""), (50.0, 50.0, "stiffness = 1e8")])
def test_a_fast_ball_does_not_pass_through_the_link(tmp_path, speed, mass, extra):
    """The issue's bullets: at 100 m/s a ball crosses its 40 mm contact reach in 0.4 ms, ten times in a plant step of
    dt/substeps = 0.5 ms. The plant cuts its step while the ball flies (swept test), so the contact acts: the run
    either records the hit (force, τ_d, a flag) or stops because the hit throws the arm out of the plausible; it
    never reports '0 N, not detected' with the arm somewhere absurd."""
    from nsmo.sim import run_scenario

    text = GOOD.replace("duration = 2.0", "duration = 1.3\nsubsteps = 2") + BULLET.format(speed=speed, mass=mass, extra=extra)
    sc = load_scenario(write(tmp_path, text))
    try:
        log = run_scenario(sc, protected=True)
    except nsmo.NsmoError as exc:
        assert "left the physically plausible" in str(exc) and mass == 50.0
        return
    S = log.signals
    k = log.event_names.index("bullet")
    hit = np.flatnonzero(S["force"][:, k] > 100.0)                         # the contact was felt ...
    assert hit.size and S["flags"][hit[0]:hit[0] + 50].any()               # ... and flagged
    assert np.abs(S["v"][hit[0] + 1] - S["v"][hit[0] - 1]).max() > 0.2      # the arm was knocked
    assert np.abs(S["q"]).max() < 10.0


def test_a_ball_beyond_what_the_plant_can_cut_is_refused(tmp_path):
    text = GOOD.replace("duration = 2.0", "duration = 2.0\nsubsteps = 2") + BULLET.format(speed=1e6, mass=0.5, extra="")
    with pytest.raises(nsmo.ConfigError, match=r"'events\[1\].speed' = 1000000.0: .* moves 5e\+05 mm per plant step"):
        load_scenario(write(tmp_path, text))


def test_a_plant_that_leaves_the_plausible_stops_the_run(tmp_path):
    from nsmo.sim import run_scenario

    huge = GOOD.replace("torque = [2.0, 0.0]", "torque = [1e6, 0.0]")
    sc = load_scenario(write(tmp_path, huge))
    with pytest.raises(nsmo.NsmoError, match=r"left the physically plausible at t = 0\.\d+ s \(joint 'joint1'"):
        run_scenario(sc, protected=False)


def test_a_relative_urdf_in_a_scenario_is_found_beside_it(tmp_path, monkeypatch):
    import shutil

    (tmp_path / "robots").mkdir()
    shutil.copy(nsmo.load_robot("paper_2dof").source, tmp_path / "robots" / "arm.urdf")
    p = write(tmp_path, GOOD.replace('robot = "paper_2dof"', 'robot = "robots/arm.urdf"'))
    monkeypatch.chdir("/")
    sc = load_scenario(p)
    assert sc.robot.n == 2 and sc.resolved["robot"] == str((tmp_path / "robots" / "arm.urdf").resolve())


def _so100() -> str:
    from nsmo.model.catalog import example_robot_data_dir

    return str(example_robot_data_dir() / "example-robot-data" / "robots" / "so_arm_description" / "urdf" / "so100.urdf")


_TOML_VALUES = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                         st.text(max_size=8), st.booleans(), st.lists(st.floats(-1e3, 1e3), max_size=4),
                         st.lists(st.text(max_size=3), max_size=2))
_KEYS = [("", "duration"), ("", "dt"), ("", "substeps"), ("", "encoder_counts"), ("", "q0"), ("", "robot"),
         ("reference", "amplitude"), ("reference", "omega"), ("reference", "kind"), ("observer", "bandwidth"),
         ("observer", "switching"), ("controller", "poles"), ("controller", "rho"), ("protection", "tau_s"),
         ("protection", "strategy"), ("protection", "hysteresis"), ("protection", "bounds"), ("protection", "phi_p"),
         ("events", "start"), ("events", "end"), ("events", "torque"), ("events", "shape"), ("events", "kind")]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(_KEYS), value=_TOML_VALUES)
def test_any_value_of_any_key_gives_a_scenario_or_an_nsmo_error(tmp_path, key, value):
    """Random TOML values in a scenario: a valid scenario or a ConfigError/UnknownNameError naming the file, never
    another exception."""
    import tomllib

    from nsmo._toml import dumps

    doc = tomllib.loads(GOOD)
    table, k = key
    target = doc if not table else doc[table][0] if table == "events" else doc.setdefault(table, {})
    target[k] = value
    p = tmp_path / "h.toml"
    p.write_text(dumps(doc))
    try:
        load_scenario(p)
    except nsmo.NsmoError as exc:
        assert "h.toml" in str(exc) or isinstance(exc, (nsmo.UnknownNameError, nsmo.UrdfError)), str(exc)


def test_limits_clip_fits_the_reference_with_a_warning(tmp_path):
    """A 4 rad sinusoid on a ±π joint is refused; with limits = "clip" (or clip=True) its amplitude becomes 0.49 of
    the range and the offset keeps it inside, with a warning naming the joint and the change."""
    text = GOOD.replace("amplitude = [0.5, 0.5]", "amplitude = [4.0, 0.5]")
    with pytest.raises(nsmo.ConfigError, match="limits"):
        load_scenario(write(tmp_path, text))
    with pytest.warns(UserWarning, match=r"joint1'.*amplitude 4 -> 3.079"):
        sc = load_scenario(write(tmp_path, "limits = \"clip\"\n" + text, "c.toml"))
    q = sc.reference.sample(np.linspace(0, 7, 1000))[0]                 # a whole period at 1 rad/s
    assert q[:, 0].max() <= np.pi and q[:, 0].min() >= -np.pi and np.ptp(q[:, 0]) > 5.5
    with pytest.warns(UserWarning, match="joint1"):
        sc2 = load_scenario(write(tmp_path, text, "d.toml"), clip=True)
    np.testing.assert_array_equal(sc2.reference.amplitude, sc.reference.amplitude)
    assert sc.resolved["reference"]["amplitude"][0] == pytest.approx(0.49 * 2 * np.pi)


def test_an_events_peak_joint_torque_is_its_own_not_the_friction(tmp_path):
    """paper-2dof's plant has friction beyond the model's: the run's tau_d holds it, tau_env only the events' torque.
    A 2 N m half-sine push on joint 1 peaks at 2 N m in tau_env and in the metrics' peak_joint_torque_Nm, and
    tau_env is 0 outside it; tau_d differs from it by the friction."""
    from nsmo.report.metrics import run_metrics
    from nsmo.sim import run_scenario

    sc = load_scenario("paper-2dof")
    from nsmo.sim.environment import TorqueEvent

    sc = sc.replace(events=[TorqueEvent("push", 0.5, 0.7, np.array([2.0, 0.0]), shape="pulse")], duration=1.0)
    log = run_scenario(sc, protected=False)
    S = log.signals
    out = (S["t"] < 0.5) | (S["t"] > 0.7)
    assert not S["tau_env"][out].any() and np.abs(S["tau_d"][out]).max() > 1e-3    # friction is in tau_d only
    assert S["tau_env"][:, 0].max() == pytest.approx(2.0, rel=1e-3) and not S["tau_env"][:, 1].any()
    m = run_metrics(log, np.array([0.9, 1.9]), sc.dt)["events"][0]
    assert m["peak_joint_torque_Nm"] == pytest.approx([2.0, 0.0], abs=2e-3)
    assert m["peak_ratio_to_tau_s"] == pytest.approx(2.0 / 0.9, rel=1e-3)


def test_event_defaults_are_the_event_classes_own(tmp_path):
    """A rope or a ball left at its defaults in a file is the event class's default (the file reader once gave a rope
    2.0 N s/m of damping while Rope() said 0.0): one place for each default."""
    import dataclasses

    from nsmo.sim.environment import Ball, Rope

    sc = load_scenario(write(tmp_path, 'robot = "paper_2dof"\nduration = 1.0\n'
                                       '[[events]]\nkind = "rope"\nstart = 0.2\nend = 0.4\n'
                                       '[[events]]\nkind = "ball"\nstart = 0.5\ndirection = [0, 1, 0]\n'))
    rope, ball = sc.events
    defaults = {cls: {f.name: f.default for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING}
                for cls in (Rope, Ball)}
    for key in ("stiffness", "damping", "length", "pull", "rise"):
        assert getattr(rope, key) == defaults[Rope][key], key
    for key in ("stiffness", "damping", "speed", "mass", "radius", "link_radius", "at", "gap"):
        assert getattr(ball, key) == defaults[Ball][key], key
    assert Rope("r", "link2", 0.2, 0.4).damping == 2.0 == rope.damping


def test_a_scenario_without_events_and_flags_runs_once(monkeypatch):
    """Issue 27 item 8: a contact-free scenario ran twice; with no event and no flag the unprotected run is the
    protected one sample for sample (checked here by running both), so it runs once. A flag brings the second run
    back (ur5-model-error flags without events: its plant is not its model)."""
    import nsmo.sim.experiment as experiment
    from nsmo.sim import run_experiment, run_scenario

    sc = load_scenario("paper-2dof").replace(events=(), duration=2.0)
    calls = []
    monkeypatch.setattr(experiment, "run_scenario", lambda *a, **k: calls.append(k["protected"]) or run_scenario(*a, **k))
    runs = run_experiment(sc)
    assert calls == [True] and runs.unprotected.protected is False and runs.protected.protected is True
    truly = run_scenario(sc, protected=False)
    for key in ("y", "u", "q", "tau_d_hat", "flags", "u_bound"):
        np.testing.assert_array_equal(runs.unprotected.signals[key], truly.signals[key])
    calls.clear()
    runs = run_experiment(load_scenario("ur5-model-error").replace(events=(), duration=3.0))
    assert calls == [True, False] and runs.protected.flags.any()


def test_a_plant_payload_on_an_unknown_frame_names_the_file_and_key(tmp_path):
    """Issue 26 item 8: [plant] errors named neither the scenario file nor the key."""
    p = tmp_path / "s.toml"
    p.write_text('robot = "paper_2dof"\nduration = 1.0\n[plant]\npayload = { frame = "nope", mass = 1.0 }\n')
    with pytest.raises(nsmo.ConfigError, match=r"s.toml: key 'plant.payload.frame' = 'nope': expected a frame of "
                                               r"paper_2dof \(universe, base_link"):
        load_scenario(p)


def test_torque_rate_limit_is_read_written_back_and_checked(tmp_path):
    from nsmo.errors import ConfigError
    from nsmo.sim.scenario import load_scenario, scenario_toml

    base = 'robot = "paper_2dof"\nduration = 0.5\n'
    good = tmp_path / "rate.toml"
    good.write_text(base + "torque_rate_limit = [500.0, 300.0]\n")
    sc = load_scenario(good)
    assert sc.torque_rate_limit.tolist() == [500.0, 300.0]
    again = tmp_path / "again.toml"
    again.write_text(scenario_toml(sc))
    assert load_scenario(again).torque_rate_limit.tolist() == [500.0, 300.0]
    bad = tmp_path / "bad.toml"
    bad.write_text(base + "torque_rate_limit = 0.0\n")
    with pytest.raises(ConfigError, match="torque_rate_limit"):
        load_scenario(bad)


def test_ur5_hold_push_holds_away_after_a_push_and_the_residual_stays():
    """The bundled stick-slip scenario shows what the real logs show (issue 24): after a push the arm holds
    milliradians away from where it was, its controller presses against static friction, and τ̂_d steps and then
    stays, for seconds; the true disturbance (the holding torque included) is what the observer reads."""
    from nsmo.sim import run_scenario

    sc = load_scenario("ur5-hold-push").with_duration(7.9)[0]
    log = run_scenario(sc, protected=False)
    S, t = log.signals, log.signals["t"]
    before, after = (t > 1.5) & (t < 1.99), (t > 3.3) & (t < 3.99)            # the 40 N push at 2 s
    err = lambda w: np.abs(S["q_ref"][w] - S["q"][w]).max(axis=0)            # noqa: E731
    assert err(after)[2] == pytest.approx(17.6e-3, abs=0.3e-3) and err(after).max() > 3 * err(before).max()
    # held: still to the micro-radian a second after (the integral of eq. 24 slips it a little now and then), while
    # tau_d_hat sits far from where it was
    assert np.abs(np.diff(S["q"][after], axis=0)).max() < 1e-6
    step = np.abs(S["tau_d_hat"][after].mean(axis=0) - S["tau_d_hat"][before].mean(axis=0))
    assert step[1] == pytest.approx(3.5, abs=0.1) and np.ptp(S["tau_d_hat"][after], axis=0).max() < 0.05 * step.max() + 0.05
    np.testing.assert_allclose(S["tau_d_hat"][after], S["tau_d"][after], atol=0.3)
