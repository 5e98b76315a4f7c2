"""Contact isolation: a single contact's link, point and force recovered from its joint torques; the contacts it
cannot resolve (the first links, two at once) reported as such; a push and a pull on one line of action give the same
torque; on a simulated UR5 that is not its model, a push on the wrist found from the observer's estimate alone."""

import numpy as np
import pinocchio as pin
import pytest

import nsmo
from nsmo.detect.isolation import ContactIsolator, isolate_intervals
from nsmo.errors import ConfigError, InputError
from nsmo.model.surface import ContactSurface

Q = np.array([0.3, -1.2, 1.4, -1.0, 1.2, 0.2])


@pytest.fixture(scope="module")
def ur5():
    robot = nsmo.load_robot("ur5")
    return robot, ContactSurface.capsules(robot, 0.05)


def contact_torque(robot, joint, local_point, force_world, q):
    """J_pᵀ F through a Pinocchio frame added at the point (independent of the isolator's kernel)."""
    model = robot.model.copy()
    jid = next(j for j in range(1, model.njoints) if model.joints[j].idx_v == joint)
    fid = model.addFrame(pin.Frame("contact", jid, 0, pin.SE3(np.eye(3), local_point), pin.FrameType.OP_FRAME))
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[:3]
    return J.T @ force_world, data.oMf[fid].translation.copy(), data.oMi[jid].rotation.copy()


def push(robot, surface, i, size, q):
    """The torque of a push of ``size`` N into the surface at candidate i, the point and the force (world)."""
    j = int(surface.joint[i])
    _, _, R = contact_torque(robot, j, surface.points[i], np.zeros(3), q)
    F = -size * (R @ surface.normals[i])
    tau, p, _ = contact_torque(robot, j, surface.points[i], F, q)
    return tau, p, F


def test_a_push_on_the_wrist_is_found(ur5):
    robot, surface = ur5
    iso = ContactIsolator(robot, np.full(6, 0.5), surface)
    rng = np.random.default_rng(3)
    for j in (3, 4, 5):
        i = int(rng.choice(surface.on(j)))
        qs = Q + np.linspace(0, 0.05, 20)[:, None]           # the arm moves a little during the push
        taus, truth = [], []
        for q in qs:
            tau, p, F = push(robot, surface, i, 40.0, q)
            taus.append(tau + rng.normal(0, 0.05, 6))
            truth.append((p, F))
        e = iso.fit(qs, np.array(taus))
        p, F = truth[e.peak]
        assert e.resolved, e.reason
        assert e.link == robot.link_names[j] and e.joint == j
        assert np.linalg.norm(e.point - p) < 0.01                         # within the 1 cm spacing
        assert abs(np.linalg.norm(e.force) / 40.0 - 1) < 0.05
        assert np.degrees(np.arccos(min(e.force @ F / (np.linalg.norm(e.force) * 40.0), 1.0))) < 10
        assert e.residual < 1 and e.spread <= iso.resolution
        np.testing.assert_allclose(e.torque, taus[e.peak], atol=0.5)     # what the contact explains


def test_the_first_links_are_reported_unresolved(ur5):
    """On the shoulder link only the base joint feels a push; on the upper arm two joints do: neither fixes a point
    and a force (three unknowns), so the estimate says so instead of guessing."""
    robot, surface = ur5
    iso = ContactIsolator(robot, np.full(6, 0.5), surface)
    rng = np.random.default_rng(4)
    for j in (0, 1):
        reasons = []
        for i in rng.choice(surface.on(j), 8, replace=False):
            tau, _, _ = push(robot, surface, int(i), 60.0, Q)
            e = iso.fit(Q, tau)
            assert not e.resolved
            reasons.append(e.reason)
        assert all("ambiguous" in r or "leaves its band" in r for r in reasons), reasons
        assert sum("ambiguous" in r for r in reasons) >= 4


def test_two_contacts_at_once_are_reported(ur5):
    """Two pushes that overlap in time (the second starts while the first is on): the torque's direction turns in
    joint space, which no contact at one point can do, so the fit is refused; either push alone is found."""
    robot, surface = ur5
    iso = ContactIsolator(robot, np.full(6, 0.5), surface)
    a, b = int(surface.on(5)[100]), int(surface.on(3)[200])
    T = 40
    sa = np.sin(np.pi * np.clip(np.arange(T) / 25, 0, 1))[:, None]
    sb = np.sin(np.pi * np.clip((np.arange(T) - 15) / 25, 0, 1))[:, None]
    ua, ub = push(robot, surface, a, 40.0, Q)[0], push(robot, surface, b, 40.0, Q)[0]
    q = np.tile(Q, (T, 1))
    e = iso.fit(q, sa * ua + sb * ub)
    assert not e.resolved and "one contact does not explain" in e.reason and e.residual > iso.fit_tolerance
    for u, i in ((ua, a), (ub, b)):
        alone = iso.fit(q, sa * u)
        assert alone.joint == surface.joint[i] and alone.residual < 1, alone.reason


def test_a_pull_at_the_opposite_point_gives_the_same_torque(ur5):
    """Why ``contact`` is an input: a push at p and a pull where its line of action leaves the capsule load the
    joints identically, so the isolator assuming a pull finds the opposite point, with the same force."""
    robot, surface = ur5
    i = int(surface.on(4)[300])
    tau, p, F = push(robot, surface, i, 40.0, Q)
    e_push = ContactIsolator(robot, np.full(6, 0.5), surface, contact="push").fit(Q, tau)
    e_pull = ContactIsolator(robot, np.full(6, 0.5), surface, contact="pull").fit(Q, tau)
    assert np.linalg.norm(e_push.point - p) < 0.01
    np.testing.assert_allclose(e_pull.force, e_push.force, atol=1.0)
    assert 0.08 < np.linalg.norm(e_pull.point - p) < 0.12                  # the capsule's diameter away
    np.testing.assert_allclose(e_pull.torque, e_push.torque, atol=0.05)


def test_side_and_intervals(ur5):
    robot, surface = ur5
    iso = ContactIsolator(robot, np.full(6, 0.5), surface)
    tau = push(robot, surface, int(surface.on(5)[10]), 40.0, Q)[0]
    side = iso.side(Q, tau)
    np.testing.assert_array_equal(side[np.abs(tau) > 0.5], np.sign(tau)[np.abs(tau) > 0.5])
    assert iso.side(Q, np.zeros(6)) is None
    q = np.tile(Q, (30, 1))
    taus = np.zeros((30, 6))
    taus[10:20] = tau
    flags = np.zeros((30, 6), dtype=bool)
    flags[11:22, 0] = True
    found = isolate_intervals(iso, q, taus, flags)
    assert [(a, b) for a, b, _ in found] == [(11, 22)] and found[0][2].resolved


def test_each_links_best_cost_and_a_search_of_every_link(ur5):
    """link_costs holds each searched link's best c(p): zero (to rounding) on the pushed link for a noise-free push,
    larger on the others; the distal search leaves the links before the last joint that stands out unsearched (NaN),
    and search="all" fills them in: a link before the contact cannot load the joints after it, so it fits worse."""
    robot, surface = ur5
    i = int(surface.on(5)[100])                          # on the last link: it loads joints 1 to 5
    tau = push(robot, surface, i, 40.0, Q)[0]
    distal = ContactIsolator(robot, np.full(6, 0.5), surface).fit(Q, tau)
    every = ContactIsolator(robot, np.full(6, 0.5), surface, search="all").fit(Q, tau)
    assert distal.joint == every.joint == 5 and distal.resolved and every.resolved
    assert np.isnan(distal.link_costs[:4]).all() and np.isfinite(distal.link_costs[4:]).all()
    np.testing.assert_allclose(every.link_costs[4:], distal.link_costs[4:])
    assert every.link_costs[5] < 1e-6 and every.link_costs[5] == np.nanmin(every.link_costs)
    assert (every.link_costs[:5] > 5.0).all()           # the links before leave some joint's torque unexplained
    none = ContactIsolator(robot, np.full(6, 0.5), surface).fit(Q, np.zeros(6))
    assert none.joint == -1 and np.isnan(none.link_costs).all()
    # a surface whose links' points are interleaved (not one run per link) gives the same costs
    order = np.random.default_rng(0).permutation(len(surface.joint))
    mixed = ContactSurface(surface.joint[order], surface.points[order], surface.normals[order], surface.link_names,
                           surface.spacing)
    again = ContactIsolator(robot, np.full(6, 0.5), mixed, search="all").fit(Q, tau)
    np.testing.assert_allclose(again.link_costs, every.link_costs, rtol=1e-12, atol=1e-12)


def test_bad_input(ur5):
    robot, surface = ur5
    with pytest.raises(ConfigError, match="contact"):
        ContactIsolator(robot, np.ones(6), surface, contact="shove")
    with pytest.raises(ConfigError, match="search.*'distal' or 'all'"):
        ContactIsolator(robot, np.ones(6), surface, search="proximal")
    with pytest.raises(ConfigError, match="threshold"):
        ContactIsolator(robot, np.zeros(6), surface)
    iso = ContactIsolator(robot, np.ones(6), surface)
    with pytest.raises(InputError, match="tau_hat"):
        iso.fit(Q, np.ones(5))
    with pytest.raises(InputError, match="finite"):
        iso.fit(Q, np.full(6, np.nan))


def test_a_simulated_push_on_a_ur5_that_is_not_its_model():
    """ur5-model-error's arm, milder (3 % heavier, rotor inertia and Coulomb friction the URDF lacks, load-dependent
    friction), the thresholds calibrated on its own contact-free motion (1.5 x the largest |τ̂_d|): a 60 N push along
    the normal of the wrist's second link, found from the sliding mode observer's estimate and the encoders."""
    from pathlib import Path

    from nsmo._toml import load_toml
    from nsmo.report.metrics import contact_errors
    from nsmo.sim import bundled_scenarios, run_scenario
    from nsmo.sim.environment import contact_link
    from nsmo.sim.scenario import scenario_from_dict

    path = bundled_scenarios()["ur5-model-error"]
    doc = load_toml(path)
    doc.update(duration=2.5, events=[])
    doc["plant"] = {"mass_scale": 1.03, "armature": 0.05, "coulomb": 0.5}
    doc["protection"].update(strategy=0, phi_p=[1.0] * 6)
    quiet = run_scenario(scenario_from_dict(doc, str(path), Path(path).parent), protected=False)
    tau_s = 1.5 * np.abs(quiet.tau_d_hat[quiet.t >= 0.5]).max(axis=0)
    doc["protection"]["tau_s"] = tau_s.tolist()
    doc["events"] = [{"name": "push", "kind": "push", "start": 1.5, "end": 1.7, "frame": "@link:4", "force": 60.0,
                      "direction": [0.0, 1.0, 0.0], "at": 0.5, "radius": 0.05, "across": True}]
    sc = scenario_from_dict(doc, str(path), Path(path).parent)
    log = run_scenario(sc, protected=False)
    S = log.signals
    flagged = S["flags"].any(axis=1)
    h = int(np.argmax(flagged & (S["t"] >= 1.5)))
    assert 1.5 < S["t"][h] < 1.55                                   # the push is detected, not a false alarm
    end = h + int(np.argmin(flagged[h:]))
    iso = ContactIsolator(sc.robot, tau_s, ContactSurface.capsules(sc.robot, 0.05))
    e = iso.fit(S["y"][h:end], S["tau_d_hat"][h:end])
    err = contact_errors(e, S, 0, h, contact_link(sc.robot, sc.events[0]))
    assert e.link == "wrist_2_link" and err["link_ok"], e.reason
    assert err["point_m"] < 0.02 and abs(err["force"]) < 0.2 and err["angle_deg"] < 5, (err, e.reason)
    assert e.residual < 1.5 and e.spread < 0.06         # points within 6 cm fit as well: 3 cm would say "resolved"


def test_strategy_2_with_the_isolated_side_on_the_paper_arm():
    """phi_p = "isolated" (the side from the contact fitted to τ̂_d, a rope: contact = "pull") against the
    simulator's geometry on paper-2dof's first rope: the same flags and the same rope tension (Table I's motion depends
    on the signs of τ̂_d and q̂̇ only), and the same label."""
    from nsmo.sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof")
    sc = sc.replace(events=sc.events[:1], duration=3.5)
    logs = {}
    for side in ("geometry", "isolated"):
        run = sc.replace(protection=sc.protection.replace(phi_p=side, contact="pull"))
        logs[side] = run_scenario(run, protected=True)
    g, i = logs["geometry"], logs["isolated"]
    assert g.flags.any() and np.array_equal(g.flags, i.flags)
    np.testing.assert_allclose(i.force[:, 0].max(), g.force[:, 0].max(), rtol=1e-9)
    labelled = [k for k, lab in enumerate(g.labels) if lab is not None]
    assert labelled and all(i.labels[k] == g.labels[k] == "rope pulling" for k in labelled)
    unprotected = run_scenario(sc, protected=False).force[:, 0].max()
    assert i.force[:, 0].max() < 0.6 * unprotected                      # the yield still halves the tension


def test_a_link_without_collision_geometry_gets_its_capsule():
    """The Unitree Z1's URDF has no <collision> on one moving link: the default surface gives it a capsule, so no
    link is left without candidates; a surface with none on the last links says so instead of failing."""
    from nsmo.detect.isolation import default_surface

    z1 = nsmo.load_robot("z1")
    mesh = ContactSurface.collision(z1)
    assert len(np.unique(mesh.joint)) < z1.n                                # the URDF's own geometry lacks one
    assert set(np.unique(default_surface(z1).joint)) == set(range(z1.n))
    ur5 = nsmo.load_robot("ur5")
    c = ContactSurface.capsules(ur5, 0.05)
    keep = c.joint < 5
    iso = ContactIsolator(ur5, np.ones(6), ContactSurface(c.joint[keep], c.points[keep], c.normals[keep],
                                                          c.link_names, 0.01))
    e = iso.fit(Q, np.full(6, 3.0))
    assert not e.resolved and "no point on the links from wrist_3_link" in e.reason
