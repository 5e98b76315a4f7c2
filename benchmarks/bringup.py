"""The bring-up of a real arm, end to end, on the bundled `ur5-model-error` scenario (docs/bringup.md).

    python benchmarks/bringup.py [--json benchmarks/results/bringup.json] [--keep DIR] [--counts N] [--bandwidth W]
    python benchmarks/bringup.py --write-docs     # docs/bringup.md's tables from the results

The variants of docs/bringup.md's encoder/bandwidth table are the runs of VARIANTS (file stem: arguments), e.g.
`python benchmarks/bringup.py --bandwidth 110 --json benchmarks/results/bringup_bw110.json`.

The scenario's simulated UR5 is 10 % heavier than its URDF, carries an unmodelled 1 kg tool and
has rotor inertia and Coulomb friction the URDF lacks. Three stages, each a `nsmo run` of the
scenario (the unprotected run: flags only, nothing reacts, so what is measured is the detector):

(a) the URDF as the model, a hand-set static τ_s = 3 N m;
(b) the model identified from a simulated 30 s `nsmo excite` run of that plant
    (`nsmo identify --method consistent`), static thresholds from `nsmo calibrate` on a
    contact-free 20 s run of the task's motion with that model;
(c) the identified model with the dynamic thresholds of the same calibration.

Per stage: false-alarm seconds (flags outside the events, after the 1 s warm-up; and on 12 s of a
contact-free motion the calibration never saw: the sinusoids at 0.7 times the amplitude and 1.3
times the frequency), detection
and latency of the rope and the ball, and each event's peak joint torque against the static
thresholds (the scenario sizes them to 1.5-4 times). Then per joint, for (b) and (c), the
smallest torque pulse (100 ms, half-sine; by bisection to 2 %) that raises a flag, placed in the
contact-free part where that joint's dynamic threshold is lowest against its static one (e.g.
at low acceleration): where a motion-dependent threshold should pay off. Deterministic; about
1.5 minutes on the project's 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _results import write_json, write_sections  # noqa: E402

import nsmo  # noqa: E402
from nsmo.detect import estimate_log  # noqa: E402
from nsmo.detect import calibrate  # noqa: E402
from nsmo.identify import identify, samples_from_log  # noqa: E402
from nsmo.identify.excite import excite  # noqa: E402
from nsmo._toml import dumps  # noqa: E402
from nsmo.identify.export import write_model  # noqa: E402
from nsmo.report.experiment import run_log  # noqa: E402
from nsmo.report.metrics import run_metrics  # noqa: E402
from nsmo.sim.environment import TorqueEvent  # noqa: E402
from nsmo.sim import Reference, load_scenario, run_scenario  # noqa: E402

POSE = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])

SCENARIO = "ur5-model-error"
PULSE_WINDOW = (2.0, 9.0)                 # each joint's pulse goes where its dynamic threshold is lowest in here
PULSE_TOLERANCE = 1.02                    # bisection to 2 %
HELD_OUT_S = 12.0


#: Set by --counts / --bandwidth (and passed to the worker processes): the encoder and the observer bandwidth.
OVERRIDES: dict = {}


def _set_overrides(overrides: dict) -> None:
    OVERRIDES.update(overrides)


def scenario(model=None, thresholds=None):
    """The bundled scenario, with the identified model and thresholds, and the command line's encoder and bandwidth."""
    sc = load_scenario(SCENARIO, model=model, protection=thresholds)
    if OVERRIDES:
        from nsmo.design import design_observer

        counts = OVERRIDES.get("counts") or sc.encoder_counts
        sc = sc.replace(encoder_counts=float(counts),
                        observer=design_observer(sc.robot, sc.dt, bandwidth=OVERRIDES.get("bandwidth"),
                                                 encoder_resolution=2 * np.pi / counts))
    return sc


def stage(model=None, thresholds=None) -> dict:
    sc = scenario(model, thresholds)
    log = run_scenario(sc, protected=False)
    pp = sc.protection
    m = run_metrics(log, pp.tau_s, sc.dt)
    return {"false_alarm_s": m["false_alarm_s"], "held_out_false_alarm_s": held_out(model, thresholds),
            "faster_false_alarm_s": held_out(model, thresholds, 1.0, 1.3),
            "events": {e["name"]: {"detected": e["detected"], "latency_ms": None if e["latency_s"] is None
                                   else round(e["latency_s"] * 1e3), "peak_joint_torque_Nm": e["peak_joint_torque_Nm"]}
                       for e in m["events"]}}


def held_out(model=None, thresholds=None, amplitude=0.7, frequency=1.3) -> float:
    """False-alarm seconds on a contact-free motion the calibration never saw: the task's sinusoids at ``amplitude``
    times the amplitude and ``frequency`` times the frequency, 12 s."""
    sc = scenario(model, thresholds)
    sc.reference.amplitude, sc.reference.omega = amplitude * sc.reference.amplitude, frequency * sc.reference.omega
    sc = sc.replace(events=(), duration=HELD_OUT_S)
    log = run_scenario(sc, protected=False)
    return run_metrics(log, sc.protection.tau_s, sc.dt)["false_alarm_s"]


def pulse_places(est, cal, sc) -> list[float]:
    """Per joint, the time in PULSE_WINDOW where its dynamic threshold (as the flag computes it on line: q̂̇, the
    reference's q̈_d, the last torque) is lowest against its static one: where a motion-dependent threshold
    should pay off."""
    sel = (est.t >= PULSE_WINDOW[0]) & (est.t <= PULSE_WINDOW[1])
    u = np.vstack([np.zeros((1, est.tau.shape[1])), est.tau[:-1]])
    a_d = sc.reference.sample(est.t)[2]
    dyn = np.minimum(cal.tau_0 + cal.c_v * np.abs(est.v_hat) + cal.c_a * np.abs(a_d) + cal.c_u * np.abs(u),
                     cal.tau_cap)
    ratio = np.where(sel[:, None], cal.tau_s / dyn, 0.0)
    return [float(est.t[k]) for k in np.argmax(ratio, axis=0)]


def flagged(model, thresholds, joint, at, amp) -> bool:
    """Whether a torque pulse of ``amp`` N m on ``joint`` at ``at`` raises a flag within 0.3 s, none before."""
    sc = scenario(model, thresholds)
    torque = np.zeros(sc.robot.n)
    torque[joint] = amp
    sc = sc.replace(events=[TorqueEvent("pulse", at, at + 0.1, torque, shape="pulse")], duration=at + 0.4)
    log = run_scenario(sc, protected=False)
    t, flags = log.signals["t"], log.signals["flags"].any(axis=1)
    return bool(flags[(t >= at) & (t < at + 0.3)].any() and not flags[(t > 1.0) & (t < at)].any())


def smallest_pulse(model, thresholds, joint, at, scale) -> float | None:
    """The smallest torque pulse (N m, to 2 %) on ``joint`` at ``at`` that ``flagged``, by bisection between
    0.05 and 4 times ``scale`` (the joint's static threshold); ``None`` if even the largest is not."""
    lo, hi = 0.05 * scale, 4.0 * scale
    if not flagged(model, thresholds, joint, at, hi):
        return None
    while hi / lo > PULSE_TOLERANCE:
        mid = float(np.sqrt(lo * hi))
        lo, hi = (lo, mid) if flagged(model, thresholds, joint, at, mid) else (mid, hi)
    return float(f"{hi:.3g}")


def bring_up(work: Path, say=lambda msg: None):
    """Identification and calibration: the identified URDF, the threshold files (static, dynamic, dynamic with
    the band's centre) in ``work``, the two calibrations (about zero, centred), the calibration run's estimate and
    its scenario."""
    ur5 = nsmo.load_robot("ur5")
    say("identifying from a 30 s excitation of the plant ...")
    traj, _ = excite(ur5, 30.0, harmonics=5, q0=POSE, iterations=40)
    sc = scenario()                               # the same plant, running the excitation instead of the task
    sc = sc.replace(reference=Reference("fourier", series=traj), q0=POSE.copy(), events=(), duration=30.0,
                    protection=sc.protection.replace(strategy=0))
    log = run_log(run_scenario(sc, protected=False), ur5.joint_names)
    ident = identify(ur5, [samples_from_log(log)], method="consistent")
    urdf, _ = write_model(ur5, ident, work, "ur5_identified")
    say("calibrating on a contact-free 20 s run with the identified model ...")
    sc = scenario(str(urdf))
    sc = sc.replace(events=(), duration=20.0)
    log = run_log(run_scenario(sc, protected=False), sc.robot.joint_names)
    est = estimate_log(sc.robot, log, gains=sc.observer)
    cal, centred = calibrate(est), calibrate(est, centre=True)
    files = {}
    for kind, tab in (("static", cal.table(dynamic=False)), ("dynamic", cal.table()), ("centred", centred.table())):
        files[kind] = work / f"thresholds_{kind}.toml"
        files[kind].write_text(dumps({"protection": tab}))
    return str(urdf), {k: str(f) for k, f in files.items()}, cal, centred, est, sc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/bringup.json"))
    ap.add_argument("--keep", type=Path, help="keep the identified model and the thresholds in this folder")
    ap.add_argument("--counts", type=float, help="encoder counts per revolution instead of the scenario's")
    ap.add_argument("--bandwidth", type=float, help="observer bandwidth, rad/s, instead of the scenario's "
                    "(with --counts alone: the recommended design's for that encoder)")
    ap.add_argument("--write-docs", action="store_true",
                    help="only rewrite docs/bringup.md's tables from benchmarks/results/bringup*.json")
    args = ap.parse_args(argv)
    if args.write_docs:
        write_docs()
        return 0
    if args.counts or args.bandwidth:
        _set_overrides({"counts": args.counts, "bandwidth": args.bandwidth})
    ur5 = nsmo.load_robot("ur5")
    out = {"scenario": SCENARIO, "overrides": dict(OVERRIDES)}
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        urdf, files, cal, centred, est, sc = bring_up(work, say=lambda msg: print(msg, flush=True))
        out["encoder_counts"], out["observer_bandwidth"] = sc.encoder_counts, sc.observer.bandwidth
        out["calibration"] = {"static": cal.table(dynamic=False), "dynamic": cal.table(), "centred": centred.table(),
                              "smallest_detectable": cal.detectable()}
        places = pulse_places(est, centred, sc)
        print("(a) the URDF, tau_s = 3 N m ...", flush=True)
        out["a"] = stage()
        print("(b) identified model, static thresholds ...", flush=True)
        out["b"] = stage(urdf, files["static"])
        print("(c) identified model, dynamic thresholds (and with the band's centre) ...", flush=True)
        out["c"] = stage(urdf, files["dynamic"])
        out["c_centred"] = stage(urdf, files["centred"])
        out["event_peak_ratio_to_static"] = {
            name: float(np.max(np.array(e["peak_joint_torque_Nm"]) / cal.tau_s)) for name, e in out["b"]["events"].items()}
        print("smallest pulse flagged per joint, (b) and (c) ...", flush=True)
        kinds = ("static", "dynamic", "centred")
        jobs = [(urdf, files[kind], j, places[j], float(cal.tau_s[j])) for j in range(ur5.n) for kind in kinds]
        with ProcessPoolExecutor(max_workers=min(2, os.cpu_count() or 1), initializer=_set_overrides,
                                 initargs=(dict(OVERRIDES),)) as pool:
            found = iter(pool.map(smallest_pulse, *zip(*jobs)))
        out["pulses"] = [{"joint": ur5.joint_names[j], "at_s": places[j], "static_tau_s": float(cal.tau_s[j]),
                          **{key: next(found) for key in ("b_Nm", "c_Nm", "c_centred_Nm")}} for j in range(ur5.n)]
    print()
    print(table(out))
    write_json(args.json, out)
    return 0


def table(out: dict) -> str:
    """The Markdown tables of docs/bringup.md: the stages, and the smallest pulse each joint's thresholds flag."""
    rows = ["| stage | false alarms (s) | held-out motion (s) | held-out, 1.3× faster (s) | rope: detected, latency "
            "| ball: detected, latency |", "| --- | --- | --- | --- | --- | --- |"]
    names = {"a": "(a) URDF, hand-set τ_s = 3 N m", "b": "(b) identified, calibrated static",
             "c": "(c) identified, calibrated dynamic", "c_centred": "(c) with the band's centre (`--centre`)"}
    for key, name in names.items():
        r = out[key]

        def cell(event):
            e = r["events"][event]
            return f"yes, {e['latency_ms']} ms" if e["detected"] else "no"

        rows.append(f"| {name} | {r['false_alarm_s']:.3f} | {r['held_out_false_alarm_s']:.3f} "
                    f"| {r['faster_false_alarm_s']:.3f} | {cell('rope pull')} | {cell('ball hit')} |")
    rows += ["", "| joint | pulse at (s) | static τ_s | smallest pulse flagged: (b) static | (c) dynamic | smaller by "
             "| (c) with the centre | smaller by |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]

    def amp(x):
        return "none" if x is None else f"{x:g}"

    def gain(b, c):
        return f"{100 * (1 - c / b):.0f} %" if b and c else "–"

    for p in out["pulses"]:
        b, c, cc = p["b_Nm"], p["c_Nm"], p["c_centred_Nm"]
        rows.append(f"| {p['joint'].removesuffix('_joint')} | {p['at_s']:.3f} | {p['static_tau_s']:.3g} | {amp(b)} "
                    f"| {amp(c)} | {gain(b, c)} | {amp(cc)} | {gain(b, cc)} |")
    return "\n".join(rows)


def calibration_table(out: dict) -> str:
    """The Markdown table of the calibration per joint: the static thresholds, the dynamic band about zero, and the
    centred band's half-width and centre."""
    st, dy, ce = (out["calibration"][k] for k in ("static", "dynamic", "centred"))
    rows = ["| joint | static τ_s | dynamic: τ_0 | c_v | c_a | c_u | centred: τ_0 | c_a | b_0 | b_c | b_v | T_b (ms) |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for i, p in enumerate(out["pulses"]):
        cells = ([st["tau_s"][i]] + [dy[k][i] for k in ("tau_s", "c_v", "c_a", "c_u")]
                 + [ce[k][i] for k in ("tau_s", "c_a", "b_0", "b_c", "b_v")])
        rows.append(f"| {p['joint'].removesuffix('_joint')} | " + " | ".join(f"{x:.3g}" for x in cells)
                    + f" | {1e3 * ce['b_lag'][i]:.3g} |")
    return "\n".join(rows)


#: The variants docs/bringup.md compares ("The encoder and the observer bandwidth"): file stem -> arguments.
VARIANTS = {"bringup": [], "bringup_bw110": ["--bandwidth", "110"], "bringup_bw200": ["--bandwidth", "200"],
            "bringup_bw333": ["--bandwidth", "333"], "bringup_counts65536": ["--counts", "65536"]}


def sweep_table(results: dict) -> str:
    """The Markdown table comparing encoders and bandwidths, from the JSON of each variant (stem -> results)."""
    rows = ["| encoder (counts/rev) | ω (rad/s) | static τ_s: pan, lift, elbow (N m) | rope, ball peak / τ_s "
            "| rope latency (b, c) | ball latency (b, c) | elbow pulse flagged (b, c centred) |",
            "| --- | --- | --- | --- | --- | --- | --- |"]

    def lat(r, name):
        e = r["events"][name]
        return f"{e['latency_ms']} ms" if e["detected"] else "missed"

    for stem in VARIANTS:
        out = results[stem]
        counts, w = out["encoder_counts"], out["observer_bandwidth"]
        ts = out["calibration"]["static"]["tau_s"]
        ratio = out["event_peak_ratio_to_static"]
        elbow = out["pulses"][2]
        rows.append(f"| 2^{round(np.log2(counts))} | {w:.0f} | {ts[0]:.2f}, {ts[1]:.2f}, {ts[2]:.2f} "
                    f"| {ratio['rope pull']:.1f}, {ratio['ball hit']:.1f} "
                    f"| {lat(out['b'], 'rope pull')}, {lat(out['c'], 'rope pull')} "
                    f"| {lat(out['b'], 'ball hit')}, {lat(out['c'], 'ball hit')} "
                    f"| {elbow['b_Nm']:g}, {elbow['c_centred_Nm']:g} N m |")
    return "\n".join(rows)


DOC = Path(__file__).resolve().parent.parent / "docs" / "bringup.md"
RESULTS = Path(__file__).resolve().parent / "results"


def doc_tables() -> dict:
    """The generated tables of docs/bringup.md, by marker, from the committed results."""
    results = {stem: json.loads((RESULTS / f"{stem}.json").read_text()) for stem in VARIANTS}
    out = results["bringup"]
    return {"stages": table(out), "calibration": calibration_table(out), "sweep": sweep_table(results)}


def write_docs() -> None:
    """Put :func:`doc_tables` between the ``<!-- bringup:NAME -->`` and ``<!-- /bringup:NAME -->`` markers."""
    write_sections(DOC, {f"bringup:{name}": tab for name, tab in doc_tables().items()})


if __name__ == "__main__":
    sys.exit(main())
