"""The reaction benchmark's targets (docs/reactions.md), on fresh runs, and its committed table kept true."""

import json
from pathlib import Path

import numpy as np
import pytest

from nsmo.errors import ConfigError
from nsmo.report.metrics import FORCE_LIMIT_N
from nsmo.report.reactions import REACTION_ORDER, reaction_row, reaction_table

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = json.loads((ROOT / "benchmarks" / "results" / "reactions.json").read_text())["rows"]
#: The same rows on an Intel Xeon (NumPy's X86_V4 kernels): a closed loop's chaotic figures follow the CPU's last bits
#: (docs/testing.md), so a fresh row must be the committed one or that machine's.
INTEL = json.loads((ROOT / "benchmarks" / "results" / "x86_v4" / "reactions.json").read_text())["rows"]
CASES = [("ur5", "clamp", 0.25), ("ur5", "ball", 0.5), ("panda", "clamp", 0.25), ("paper_2dof", "clamp", 0.5)]


@pytest.fixture(scope="module")
def fresh():
    return {(r, e, s, str(x)): reaction_row(r, e, s, x) for r, e, s in CASES for x in REACTION_ORDER}


def _same_row(row, old) -> list:
    """The keys where ``row`` is not ``old`` (floats to 0.1 %)."""
    return [k for k, v in row.items() if not (v == pytest.approx(old[k], rel=1e-3, abs=1e-3) if isinstance(v, float)
                                              else v == old[k])]


def test_fresh_rows_equal_the_committed_ones(fresh):
    committed, intel = ({(r["robot"], r["event"], r["speed_m_s"], r["reaction"]): r for r in rows}
                        for rows in (COMMITTED, INTEL))
    for key, row in fresh.items():
        assert row.keys() == committed[key].keys(), key
        assert not _same_row(row, committed[key]) or not _same_row(row, intel[key]), (key, _same_row(row, committed[key]))


def test_the_docs_table_is_the_committed_results():
    text = (ROOT / "docs" / "reactions.md").read_text()
    start, end = "<!-- reactions:table -->", "<!-- /reactions:table -->"
    assert text[text.index(start) + len(start):text.index(end)].strip() == reaction_table(COMMITTED)


def test_clamping_at_025_m_s_stays_under_140_N_with_retract_float_and_admittance(fresh):
    for robot in ("ur5", "panda"):
        for s in ("retract", "float", "admittance"):
            assert fresh[(robot, "clamp", 0.25, s)]["peak_force_N"] <= FORCE_LIMIT_N, (robot, s)
    assert fresh[("ur5", "clamp", 0.25, "0")]["peak_force_N"] > 2 * FORCE_LIMIT_N     # what it protects from


def test_no_reaction_raises_a_ball_impacts_peak_by_more_than_5_percent(fresh):
    base = fresh[("ur5", "ball", 0.5, "0")]["peak_force_N"]
    for s in REACTION_ORDER[1:]:
        assert fresh[("ur5", "ball", 0.5, str(s))]["peak_force_N"] <= 1.05 * base, s


def test_every_stop_category_reaches_rest_within_50_ms_of_the_flag_on_the_ur5(fresh):
    for event, speed in (("clamp", 0.25), ("ball", 0.5)):
        for s in ("stop0", "stop1", "stop2"):
            rest = fresh[("ur5", event, speed, s)]["rest_after_flag_s"]
            assert rest is not None and rest <= 0.05, (event, s, rest)


def test_the_hold_sweep_is_what_the_docs_say_and_stop2_on_the_ur5_rests_within_50_ms():
    """docs/reactions.md's stop2 hold sweep is a fresh run of benchmarks/stop2_hold.py's; with the UR5's hold
    (nsmo.sim.reactions.HOLD_POLES) every one of its four cases is at rest within 50 ms of the flag, and with the
    controller's poles two are not."""
    from nsmo.sim.reactions import HOLD_POLES

    mod = _stop2_hold()
    rows = mod.sweep()
    text = (ROOT / "docs" / "reactions.md").read_text()
    assert f"<!-- reactions:hold -->\n{mod.sweep_table(rows)}\n<!-- /reactions:hold -->" in text
    ur5 = next(r for r in rows if r["robot"] == "ur5" and r["hold_poles"] == HOLD_POLES["ur5"])
    assert all(ur5[f"{e} {s}"][0] <= 50.0 for e, s in mod.CASES), ur5
    soft = next(r for r in rows if r["robot"] == "ur5" and r["hold_poles"] is None)
    assert sum(soft[f"{e} {s}"][0] > 50.0 for e, s in mod.CASES) == 2


def test_no_reaction_commands_beyond_the_effort_limits(fresh):
    assert all(r["peak_torque_ratio"] <= 1.0 + 1e-9 for r in fresh.values())


def test_float_holds_the_arms_weight():
    """While it floats, the command is the gravity torque of the true arm (the case's plant keeps the masses) to 2 %."""
    from nsmo.sim import run_scenario
    from nsmo.sim.reactions import reaction_case

    sc = reaction_case("ur5", "clamp", 0.25, "float")
    log = run_scenario(sc)
    S = log.signals
    floating = np.nonzero(S["mode"] == 1)[0]
    assert len(floating) > 50
    truth = sc.true_robot
    worst = 0.0
    for k in floating[::10]:
        g = truth.gravity(S["q"][k])
        big = np.abs(g) > 1.0
        worst = max(worst, float((np.abs(S["u"][k] - g)[big] / np.abs(g[big])).max()))
    assert worst <= 0.02


def test_the_plant_is_the_model_with_more_rotor_inertia_and_friction_on_every_arm():
    """The paper arm's sidecar has rotor inertia: the case's plant adds to it (it once replaced it, which made the
    plant 3.5 times lighter than its model)."""
    import pinocchio as pin

    from nsmo.sim.reactions import reaction_case

    for robot in ("paper_2dof", "ur5", "panda"):
        sc = reaction_case(robot, "ball", 0.25, "stop2")
        model, plant = sc.robot, sc.true_robot
        np.testing.assert_allclose(plant.armature, model.armature + 0.05)
        np.testing.assert_allclose(plant.coulomb, model.coulomb + 0.5)
        M = pin.crba(model.model, model.model.createData(), sc.q0)
        Mp = pin.crba(plant.model, plant.model.createData(), sc.q0)
        assert np.all(np.diag(Mp) >= np.diag(M) + 0.05 - 1e-9), robot


def test_a_stopped_arm_stays_stopped_in_the_simulation():
    from nsmo.sim import run_scenario
    from nsmo.sim.reactions import reaction_case

    log = run_scenario(reaction_case("ur5", "ball", 0.25, "stop2"))
    mode = log.signals["mode"]
    first = int(np.argmax(mode != 0))
    assert set(np.unique(mode[first:])) <= {1, 3} and mode[-1] == 3        # never back to the task (0 or 2)
    assert np.abs(log.signals["v"][-200:]).max() < 0.01


def test_bad_case_names_the_key():
    from nsmo.sim.reactions import reaction_case

    with pytest.raises(ConfigError, match="event"):
        reaction_case("ur5", "rope", 0.25, 0)
    with pytest.raises(ConfigError, match="speed"):
        reaction_case("ur5", "clamp", -1.0, 0)


def _stop2_hold():
    import importlib.util

    spec = importlib.util.spec_from_file_location("stop2_hold", ROOT / "benchmarks" / "stop2_hold.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_why_stop2_is_late_on_the_ur5_is_what_the_docs_say():
    """docs/reactions.md's account of stop2 at 0.5 m/s (benchmarks/stop2_hold.py): the ball still presses well after
    the stop's reference is at rest and the held elbow gives way at about three times the rest speed, at the rate its
    load changes over its stiffness; with the plant equal to the model the stops are as late (111 and 67 ms)."""
    from nsmo.report.metrics import REST_SPEED

    mod = _stop2_hold()
    ball = mod.case("ball", False)
    assert ball["rest_ms"] == pytest.approx(121, abs=0.5) and ball["held_ms"] == pytest.approx(21, abs=0.5)
    assert ball["contact_after_flag_ms"] == pytest.approx(85, abs=0.5)
    assert ball["elbow_speed"] > 2.5 * REST_SPEED and ball["elbow_stiffness"] == pytest.approx(2722, rel=0.01)
    assert 0.5 < (ball["elbow_load_rate"] / ball["elbow_stiffness"]) / ball["elbow_speed"] < 1.0
    assert mod.case("ball", True)["rest_ms"] == pytest.approx(111, abs=0.5)
    clamp = mod.case("clamp", True)
    assert clamp["rest_ms"] == pytest.approx(67, abs=0.5) and mod.case("clamp", False)["speed_at_hold"] > 0.15
