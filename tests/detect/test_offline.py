"""nsmo estimate: the observer offline over a log reproduces the run's own estimate, and refuses bad input whole."""


import numpy as np
import pytest

import nsmo
from nsmo.cli import main
from nsmo.detect import estimate_log
from nsmo.io import JointLog


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "paper"
    assert main(["run", "paper-2dof", "--duration", "6", "--out", str(out), "--csv", "--no-html"]) == 0
    return out


def test_estimate_on_a_plant_the_model_lacks_reads_the_missing_torque(paper_arm):
    """The log's arm has 30 % more rotor inertia and Coulomb friction the model lacks: τ̂_d is that torque."""
    from nsmo.sim import Plant, quantize

    true = nsmo.load_robot("paper_2dof", armature=1.3 * paper_arm.armature, coulomb=[0.3, 0.2])
    dt, m = 0.002, 3000
    plant = Plant(true, dt, substeps=4)
    t = np.arange(m) * dt
    q, tau, missing = np.zeros((m, 2)), np.zeros((m, 2)), np.zeros((m, 2))
    for k in range(m):
        q[k] = quantize(plant.q, 2**16)
        tau[k] = [1.2 * np.sin(2.0 * t[k]), 0.5 * np.cos(3.0 * t[k])]
        # the torque the model lacks at the true state: τ_d = τ_model(q, q̇, q̈) − u (eqs. 1–2)
        a = true.forward_dynamics(plant.q, plant.v, tau[k])
        missing[k] = paper_arm.inverse_dynamics(plant.q, plant.v, a) - tau[k]
        plant.step(tau[k])
    est = estimate_log(paper_arm, JointLog(t, q, paper_arm.joint_names, tau=tau))
    sel = slice(500, m - 50)
    err = est.tau_d_hat[sel] - missing[sel]
    assert np.abs(missing[sel]).max() > 0.25                       # the model error is not small
    assert np.sqrt((err ** 2).mean()) < 0.2 * np.sqrt((missing[sel] ** 2).mean())




def test_a_joint_flagged_most_of_the_log_gets_a_note_that_says_what_to_do(paper_arm):
    """Thresholds far below what the model's error makes: most of the log flagged, and the notes say it is the model
    and point to identify and calibrate; with the scenario's thresholds, no such note."""
    import nsmo
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof").replace(duration=3.0, events=())
    log = run_log(run_scenario(sc, protected=False), paper_arm.joint_names)
    low = estimate_log(paper_arm, log, gains=sc.observer, protection=nsmo.ProtectionParams(n=2, strategy=0, tau_s=1e-4))
    notes = [n for n in low.notes if "flagged" in n]
    assert len(notes) == 2 and all("nsmo identify" in n and "nsmo calibrate" in n for n in notes)
    assert low.flags.mean() > 0.5
    fine = estimate_log(paper_arm, log, gains=sc.observer, protection=sc.protection.replace(strategy=0))
    assert not [n for n in fine.notes if "flagged" in n]


def test_a_bags_flagged_intervals_print_from_the_logs_start(paper_arm):
    """Issue 27 item 6: a bag's stamps are epoch seconds; the intervals print from the log's first sample, the stamps
    beside them; a log that starts at 0 prints them once."""
    from nsmo.report.estimate import estimate_text
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof").replace(duration=2.5)           # the rope pulls at 1.5 s
    log = run_log(run_scenario(sc, protected=False), paper_arm.joint_names)
    epoch = JointLog(log.t + 1_000_000.0, log.q, log.joint_names, tau=log.tau)     # stamps 11.6 days on
    for data, stamps in ((log, False), (epoch, True)):
        est = estimate_log(paper_arm, data, gains=sc.observer, protection=sc.protection.replace(strategy=0))
        rows = est.flagged_intervals()
        assert rows and 1.5 <= rows[0]["start_rel"] <= 1.6
        text = estimate_text(paper_arm, est.summary(), "arm.bag")
        assert f"{rows[0]['start_rel']:10.3f} .. " in text
        assert ("(stamps 1000001." in text) is stamps


def test_flags_during_the_observers_start_up_are_said_to_be_its(paper_arm):
    """Issue 26 item 8: a log that starts mid-motion flagged the observer's start-up with no mention of it."""
    from nsmo.report.experiment import run_log
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof").replace(duration=4.0, events=())
    log = run_log(run_scenario(sc, protected=False), paper_arm.joint_names)
    mid = JointLog(log.t[1200:] - log.t[1200], log.q[1200:], log.joint_names, tau=log.tau[1200:])  # at 1.2 rad/s
    low = nsmo.ProtectionParams(n=2, strategy=0, tau_s=0.5)
    est = estimate_log(paper_arm, mid, gains=sc.observer, protection=low)
    assert est.flags[:50].any()
    assert any("observer's start-up" in n and "piece 1" in n for n in est.notes)
    calm = estimate_log(paper_arm, log, gains=sc.observer, protection=low)     # from rest: no such note
    assert not any("start-up" in n for n in calm.notes)


def test_estimate_isolates_each_flagged_contact(tmp_path):
    """A simulated UR5 log (encoders and torques only) with a 60 N push on its last link: ``nsmo estimate`` flags it
    and names the link, the point and the force, in its text and in summary.json."""
    import json

    from nsmo.io import write_csv
    from nsmo.model.surface import link_segment
    from nsmo.sim import load_scenario, run_scenario
    from nsmo.sim.environment import Push

    ur5 = nsmo.load_robot("ur5")
    push = Push(name="push", frame="wrist_3_link", start=1.0, end=1.2, force=60.0, direction=[1.0, 0.0, 0.0],
                segment=link_segment(ur5, "wrist_3_link"), at=0.5, radius=0.05, across=True)
    sc = load_scenario("ur5-model-error").replace(duration=2.0, plant_robot=None, friction=None, events=(push,))
    log = run_scenario(sc, protected=False)
    csv = tmp_path / "log.csv"
    write_csv(JointLog(log.t, log.y, sc.robot.joint_names, tau=log.u), csv)
    out = tmp_path / "est"
    assert main(["estimate", str(csv), "--robot", "ur5", "--out", str(out), "--tau-s", "0.5", "--capsules", "0.05",
                 "--no-html"]) == 0     # the simulated arm's surface: capsules between the joints
    contacts = json.loads((out / "summary.json").read_text())["contacts"]
    touch = [c for c in contacts if c["start_rel"] < 1.2 and c["end_rel"] > 1.0]
    assert len(touch) == 1 and touch[0]["link"] == "wrist_3_link", contacts
    truth = log.signals["contact_point"][:, 0]
    truth = truth[np.isfinite(truth).all(axis=1)]
    assert np.linalg.norm(truth - np.array(touch[0]["point"]), axis=1).min() < 0.03
    assert abs(touch[0]["force_n"] / 60.0 - 1) < 0.2
