"""Where and how hard, from the encoders alone: a push on a UR5's wrist, found by the observer's estimate.

    python examples/isolate_contact.py

A UR5 whose simulated arm is 3 % heavier than its URDF, with rotor inertia and friction the URDF lacks, follows a
slow sinusoid; the thresholds come from 2.5 s of its own contact-free motion; then someone pushes its last link
(60 N for 0.2 s, along the surface's normal). The sliding mode observer's τ̂_d flags it, and
nsmo.detect.isolation finds the link, the point and the force; the simulator's own contact is printed beside them
(docs/isolation.md).
"""

import numpy as np

import nsmo
from nsmo.detect.isolation import ContactIsolator, isolate_intervals
from nsmo.model.surface import ContactSurface, link_segment
from nsmo.sim import load_scenario, run_scenario
from nsmo.sim.environment import Push

ur5 = nsmo.load_robot("ur5")
plant = nsmo.load_robot("ur5", armature=0.05, coulomb=0.5)          # the arm the URDF does not quite describe
sc = load_scenario("ur5-model-error").replace(duration=2.5, events=(), plant_robot=plant, friction=None)
sc = sc.replace(protection=sc.protection.replace(strategy=0))

quiet = run_scenario(sc, protected=False)                            # contact-free: the thresholds
tau_s = 1.5 * np.abs(quiet.tau_d_hat[quiet.t >= 0.5]).max(axis=0)
print("thresholds tau_s:", np.round(tau_s, 3).tolist(), "N m")

push = Push(name="push", frame="wrist_3_link", start=1.5, end=1.7, force=60.0, direction=[1.0, 0.0, 0.0],
            segment=link_segment(ur5, "wrist_3_link"), at=0.5, radius=0.05, across=True)
sc = sc.replace(events=(push,), protection=sc.protection.replace(tau_s=tau_s))
log = run_scenario(sc, protected=False)

iso = ContactIsolator(ur5, tau_s, ContactSurface.capsules(ur5, 0.05))    # the simulated arm's surface
after = log.t >= 0.5                                                  # past the observer's start-up
for start, end, c in isolate_intervals(iso, log.y[after], log.tau_d_hat[after], log.flags[after]):
    start, end = start + int(np.argmax(after)), end + int(np.argmax(after))
    k = start + c.peak
    print(f"flagged {log.t[start]:.3f} .. {log.t[end - 1]:.3f} s: {c.link}, "
          f"point {np.round(c.point, 3).tolist()} m, force {np.linalg.norm(c.force):.1f} N, "
          f"residual {c.residual:.2f} sigma, {'resolved' if c.resolved else 'unresolved: ' + c.reason}")
    true_p, true_f = log.signals["contact_point"][k, 0], log.signals["contact_force"][k, 0]
    if np.isfinite(true_p).all():
        cos = c.force @ true_f / (np.linalg.norm(c.force) * np.linalg.norm(true_f))
        print(f"  the simulator's contact then: point {np.round(true_p, 3).tolist()} m, force "
              f"{np.linalg.norm(true_f):.1f} N; error {100 * np.linalg.norm(c.point - true_p):.1f} cm, "
              f"{np.degrees(np.arccos(min(cos, 1.0))):.1f} deg")
