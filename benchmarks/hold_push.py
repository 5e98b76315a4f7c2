"""A UR5 that sticks, held still and moving, pushed: the absolute band against the two-level detector (issue 24).

    python benchmarks/hold_push.py [--json benchmarks/results/hold_push.json] [--minutes 10] [--runs 3]
    python benchmarks/hold_push.py --write-docs        # docs/bringup.md's table from benchmarks/results/hold_push.json

The bundled `ur5-hold-push` plant (ur5-model-error's, with stick-slip friction: static above Coulomb, a Stribeck
curve, a stick band, load-dependent friction), brought up as docs/bringup.md does:

1. the model identified from a 30 s excitation of the plant (`nsmo.sweep.prepare.identify_plant`);
2. thresholds calibrated on `--calibration-s` (default 180) of contact-free holding and motion (holds of 3-5 s at
   poses 0.2-0.4 rad apart, 2 s moves between them; `calibrate(..., change=True)`, armed by the reference's
   acceleration): the absolute band (static, `tau_s`) and the change detector (`tau_c`, baseline T_b = 1 s) with
   three floors (`FLOORS`): calibration's own (`CHANGE_FLOOR` tau_s), a quarter of the band, and none (the quantile
   alone);
3. per joint-loading place (the upper arm and the forearm, pushed while holding, 4 s into a hold, and while
   moving), the smallest 300 ms half-sine push (by bisection to 2 %) the band and the first two change detectors
   flag within 50 ms of its onset, and the smallest that changes any encoder reading in those 50 ms at all: below it
   a stuck joint's friction takes the push, and no detector that reads the encoders alone can see it (so absolute /
   that push is the most any such detector could gain on the band);
4. false-alarm seconds of every detector over `--runs` held-out runs of `--minutes` of contact-free holding and
   motion each (other poses, other hold times; seeds 2, 3, ...), after a 1 s warm-up.

Deterministic; about 12 minutes here for 30 minutes of simulated holding and motion.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _results import write_json, write_sections  # noqa: E402

from nsmo.detect import ProtectionParams, calibrate, estimate_log  # noqa: E402
from nsmo.detect.calibration import CHANGE_FLOOR  # noqa: E402
from nsmo.detect.flag import flag_record  # noqa: E402
from nsmo.report.experiment import run_log  # noqa: E402
from nsmo.sim import Reference, load_scenario, run_scenario  # noqa: E402
from nsmo.sim.environment import Push  # noqa: E402
from nsmo.model.surface import link_segment  # noqa: E402
from nsmo.sweep.prepare import identify_plant  # noqa: E402

SCENARIO = "ur5-hold-push"
WITHIN_S = 0.05
PUSH_S = 0.3
#: Where the pushes go: (name, link frame key, direction in the link's frame, in a hold or while moving).
PLACES = (("upper arm, holding", "@link:1", (1.0, 0.0, 0.0), "hold"),
          ("forearm, holding", "@link:2", (1.0, 0.0, 0.0), "hold"),
          ("forearm, sideways, holding", "@link:2", (0.0, 1.0, 0.0), "hold"),
          ("forearm, moving", "@link:2", (1.0, 0.0, 0.0), "move"))


def hold_and_move(q0: np.ndarray, duration: float, seed: int) -> Reference:
    """Holds of 3-5 s at poses 0.2-0.4 rad from q0 (the first at q0), 2 s moves between them (quintic)."""
    rng = np.random.default_rng(seed)
    times, poses, t, pose = [0.0], [q0.copy()], 0.0, q0.copy()
    while t < duration:
        t += rng.uniform(3.0, 5.0)
        times.append(t)
        poses.append(pose.copy())                                   # the hold
        pose = q0 + rng.choice([-1.0, 1.0], q0.shape) * rng.uniform(0.2, 0.4, q0.shape) * (rng.random(q0.shape) < 0.7)
        t += 2.0
        times.append(t)
        poses.append(pose.copy())                                   # the move
    return Reference("waypoints", times=np.array(times), positions=np.array(poses))


def contact_free(sc, duration: float, seed: int):
    ref = hold_and_move(sc.q0, duration, seed)
    return sc.replace(reference=ref, events=(), duration=duration)


def estimate(sc):
    log = run_scenario(sc, protected=False)
    return estimate_log(sc.robot, run_log(log, sc.robot.joint_names), gains=sc.observer)


def flags_of(sc, est, pp: ProtectionParams) -> np.ndarray:
    """Whether any joint is flagged, per sample, as the control cycle flags: static thresholds, and for the change
    detector's arming q̂̇ and the reference's acceleration q̈_d."""
    a = sc.reference.sample(est.t - est.t[0])[2]
    return flag_record(pp.flag(est.dt), est.tau_d_hat, est.v_hat, a, np.zeros_like(a)).flags.any(axis=1)


def flagged_s(sc, est, pp: ProtectionParams, skip: float = 1.0) -> float:
    flags = flags_of(sc, est, pp)
    return float((flags & (est.t - est.t[0] >= skip)).sum() * est.dt)


def push_scenario(sc, place, force: float):
    _, frame_key, direction, when = place
    start = 6.0 if when == "hold" else 9.0                         # 4 s into the first hold, or mid-move
    from nsmo.sim.scenario import resolve_frame

    frame = resolve_frame(sc.robot, frame_key, "hold_push", "frame")
    push = Push(name="push", frame=frame, start=start, end=start + PUSH_S, force=force, direction=np.array(direction),
                segment=link_segment(sc.robot, frame), at=0.8)
    return sc.replace(events=(push,), duration=start + 1.0), start


def detected(sc, place, force: float, pp: ProtectionParams) -> bool:
    scp, start = push_scenario(sc, place, force)
    est = estimate(scp)
    flags = flags_of(scp, est, pp)
    window = (est.t >= start - 0.002) & (est.t <= start + WITHIN_S)
    before = flags[(est.t >= start - 0.5) & (est.t < start - 0.002)].any()
    return bool(flags[window].any() and not before)


def smallest_push(sc, place, pp: ProtectionParams | None, hi: float = 400.0) -> float | None:
    """The smallest push (N, by bisection to 2 %) that ``pp``'s flag detects within 50 ms of its onset, or with
    ``pp = None`` that changes any encoder reading in that window at all (:func:`moves`); ``None`` above ``hi``."""
    if pp is None:
        quiet = readings(sc, place, 0.0)                 # the run without the push, once for the bisection
        seen = lambda f: moves(sc, place, f, quiet)      # noqa: E731
    else:
        seen = lambda f: detected(sc, place, f, pp)      # noqa: E731
    if not seen(hi):
        return None
    lo = 1.0
    if seen(lo):
        return lo
    while hi / lo > 1.02:
        mid = np.sqrt(lo * hi)
        lo, hi = (lo, mid) if seen(mid) else (mid, hi)
    return float(hi)


def readings(sc, place, force: float) -> np.ndarray:
    """The encoder readings from 2 ms before a push's onset to 50 ms after it."""
    scp, start = push_scenario(sc, place, force)
    S = run_scenario(scp, protected=False).signals
    return S["y"][(S["t"] >= start - 0.002) & (S["t"] <= start + WITHIN_S)]


def moves(sc, place, force: float, quiet: np.ndarray | None = None) -> bool:
    """Whether the push changes any encoder reading within 50 ms of its onset, against the same run without it
    (``quiet``, its :func:`readings`, if known). A push that does not is seen by no detector that reads the encoders
    alone (a stuck joint's friction takes it)."""
    return bool(np.any(readings(sc, place, force) != (readings(sc, place, 0.0) if quiet is None else quiet)))


RESULTS = Path(__file__).resolve().parent / "results" / "hold_push.json"
DOC = Path(__file__).resolve().parent.parent / "docs" / "bringup.md"


def table(out: dict) -> str:
    """docs/bringup.md's table of a run's results."""
    def n(x):                      # 1 N is where the bisection starts: seen there, the push may be smaller still
        return "not within 400 N" if x is None else "≤ 1 N" if x <= 1.0 else f"{x:.0f} N"

    def ratio(v, below=None):     # below: the push it divides, when the bisection's 1 N start was already seen
        return "–" if v is None else f"≥ {v:.0f}" if below is not None and below <= 1.0 else f"{v:.2f}"

    fl = {k: f"τ_c ≥ {v:g} τ_s" for k, v in out["floors"].items()}
    lines = ["| push (300 ms half-sine, 80 % along the link) | absolute band alone | two-level "
             f"({fl['two_level']}) | ratio | two-level ({fl['two_level_quarter']}) | ratio | the encoders change from | "
             "the most any encoder-only detector could gain |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for place, r in out["places"].items():
        lines.append(f"| {place} | {n(r['absolute_N'])} | {n(r['two_level_N'])} | {ratio(r['ratio'])} | "
                     f"{n(r['two_level_quarter_N'])} | {ratio(r['quarter_ratio'])} | "
                     f"{n(r['encoders_N'])} | {ratio(r['most_ratio'], r['encoders_N'])} |")
    fa, tc = out["false_alarm_s"], out["tau_c"]
    lines += ["", f"Calibrated on {out['calibration_s']:g} s. Thresholds (N m, shoulder pan to wrist 3): absolute τ_s = "
              + ", ".join(f"{x:.2f}" for x in out["tau_s"]) + "; change τ_c = "
              + ", ".join(f"{x:.2f}" for x in tc["two_level"]) + f" ({fl['two_level']}), "
              + ", ".join(f"{x:.2f}" for x in tc["two_level_quarter"]) + f" ({fl['two_level_quarter']}), "
              + ", ".join(f"{x:.2f}" for x in tc["two_level_quantile"]) + f" (the quantile alone); T_β = "
              f"{out['baseline_time_s']:g} s. False alarms over {out['held_out_s'] / 60:.0f} min of held-out "
              f"contact-free holding and motion: {fa['absolute']:.3f} s (absolute), {fa['two_level']:.3f} s "
              f"({fl['two_level']}), {fa['two_level_quarter']:.3f} s ({fl['two_level_quarter']}), "
              f"{fa['two_level_quantile']:.3f} s (the quantile alone)."]
    return "\n".join(lines)


def write_docs() -> None:
    import json

    write_sections(DOC, {"hold_push:table": table(json.loads(RESULTS.read_text()))})


#: The change detector's thresholds compared: calibration's floor (CHANGE_FLOOR τ_s), a quarter of the band, and the
#: quantile alone (its false alarms only).
FLOORS = {"two_level": CHANGE_FLOOR, "two_level_quarter": 0.25, "two_level_quantile": 0.0}


def measure(sc, calibration_s: float, minutes: float, runs: int) -> dict:
    """Steps 2-4 of the module docstring on the identified scenario ``sc``."""
    cal_sc = contact_free(sc, calibration_s, seed=1)
    cal_est = estimate(cal_sc)
    accs = [cal_sc.reference.sample(cal_est.t)[2]]
    cals = {k: calibrate([cal_est], change=True, accelerations=accs, change_floor=f) for k, f in FLOORS.items()}
    tau_s, T_b = cals["two_level"].tau_s, cals["two_level"].baseline_time
    common = dict(n=sc.robot.n, strategy=0, hysteresis=sc.protection.hysteresis, hold=sc.protection.hold)
    detectors = {"absolute": ProtectionParams(**common, tau_s=tau_s),
                 **{k: ProtectionParams(**common, tau_s=tau_s, tau_c=c.tau_c, baseline_time=T_b) for k, c in cals.items()}}
    out = {"scenario": SCENARIO, "calibration_s": calibration_s, "tau_s": tau_s.tolist(), "baseline_time_s": T_b,
           "floors": FLOORS, "tau_c": {k: c.tau_c.tolist() for k, c in cals.items()}, "places": {}}
    for place in PLACES:
        r = {f"{k}_N": smallest_push(sc, place, detectors[k]) for k in ("absolute", "two_level", "two_level_quarter")}
        r["encoders_N"] = smallest_push(sc, place, None)
        a = r["absolute_N"]
        for k, key in (("two_level_N", "ratio"), ("two_level_quarter_N", "quarter_ratio"), ("encoders_N", "most_ratio")):
            r[key] = None if a is None or r[k] is None else a / r[k]
        out["places"][place[0]] = r
        print(place[0], r, flush=True)
    out["held_out_s"] = 60.0 * minutes * runs
    out["false_alarm_s"] = dict.fromkeys(detectors, 0.0)
    for seed in range(2, 2 + runs):                      # held-out: other poses and hold times than calibration's
        held_sc = contact_free(sc, 60.0 * minutes, seed=seed)
        held = estimate(held_sc)
        for k, pp in detectors.items():
            out["false_alarm_s"][k] += flagged_s(held_sc, held, pp)
    print(out["false_alarm_s"], flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path)
    ap.add_argument("--minutes", type=float, default=10.0, help="minutes of each held-out run")
    ap.add_argument("--runs", type=int, default=3, help="held-out runs (seeds 2, 3, ...)")
    ap.add_argument("--calibration-s", type=float, default=180.0, help="contact-free holding and motion calibrated on")
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args(argv)
    if args.write_docs:
        write_docs()
        return 0
    base = load_scenario(SCENARIO)
    with tempfile.TemporaryDirectory() as tmp:
        sc = load_scenario(SCENARIO, model=str(identify_plant(base, Path(tmp))))
        out = measure(sc, args.calibration_s, args.minutes, args.runs)
    if args.json:
        write_json(args.json, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
