"""The ``nsmo`` command line (arguments in :mod:`nsmo._parser`). It only wires: the work comes from the pipeline's
stages, the text it prints and the files it writes from :mod:`nsmo.report`. Every :class:`nsmo.NsmoError` is printed
as ``nsmo: error: <message>`` on stderr with exit status 2, never as a traceback."""

from __future__ import annotations

import sys
from typing import Sequence

from ._parser import (LMI_MAX_JOINTS, attach_negative_values, build_parser, contact_options, drive_load, drive_protection,
                      flag_thresholds, identify_options, input_paths, log_options, observer_options, per_joint_option)
from .errors import NsmoError


def _cmd_robots(args) -> int:
    from .model import available_robots, load_robot
    from .report.robot import catalog_table

    print(catalog_table([(e, load_robot(e.name).n if args.check else None) for e in available_robots()], args.check))
    return 0


def _cmd_info(args) -> int:
    from .model import load_robot
    from .report.robot import robot_text

    print(robot_text(load_robot(args.robot)))
    return 0


def _cmd_design(args) -> int:
    from .design import ControllerGains, ObserverGains, design_controller, design_observer, design_report
    from .model import load_robot
    from .report.design import design_text

    if args.lipschitz_samples < 1:
        raise NsmoError(f"--lipschitz-samples {args.lipschitz_samples}: expected at least 1 sample")
    robot = load_robot(args.robot)
    opts = observer_options(args, robot)
    lmi = not args.no_lmi and robot.n <= LMI_MAX_JOINTS
    if not args.no_lmi and not lmi:
        print(f"note: the Appendix I LMI is skipped above {LMI_MAX_JOINTS} joints (it grows as (3n)^2 variables; "
              f"{robot.n} joints could take minutes); the certified gamma is still computed", flush=True)
    if args.preset == "paper":
        og = ObserverGains.paper(robot.n)
        cg = ControllerGains.paper(og) if robot.n == 2 else design_controller(robot, og)
    else:
        og = design_observer(robot, args.dt, **opts)
        cg = design_controller(robot, og)
    rep = design_report(robot, og, cg, lipschitz_samples=args.lipschitz_samples, lmi=lmi)
    print(design_text(robot, og, rep, args.dt, as_json=args.json))
    return 0


def _cmd_run(args) -> int:
    from pathlib import Path

    from ._numba import kernels_cached, mark_kernels_cached
    from .report.folder import check_out_dir, check_out_file
    from .report.experiment import ball_radii, summary_table, write_experiment
    from .report.viz import live_replay, run_replay, write_replay_html
    from .sim import load_scenario, run_experiment

    if args.scenario_file and args.scenario:
        raise NsmoError("give either a bundled scenario name or --scenario FILE, not both")
    source = args.scenario_file or args.scenario
    if source is None:
        raise NsmoError("no scenario: give a bundled name (see `nsmo scenarios`) or --scenario FILE")
    if args.speed <= 0:
        raise NsmoError(f"--speed {args.speed}: expected a positive playback speed")
    if source == "generic-rope-ball" and args.robot and not args.scenario_file:
        sc = _sized_generic(args)          # the generic scenario's events, sized to this robot
    else:
        sc = load_scenario(source, robot=args.robot, model=args.model, protection=args.thresholds,
                           clip=args.clip_to_limits, strategy=args.strategy)
    if args.duration is not None:
        sc, left_out = sc.with_duration(args.duration)
        if left_out:
            print(f"note: --duration {args.duration:g} s leaves out the events that start later: {left_out}")
    out = check_out_dir(args.out or f"nsmo-run-{sc.name}", inputs=input_paths(args))
    html = None if args.no_html else Path(args.html) if args.html else out / "replay.html"
    inside = html is not None and html.parent.resolve() == out.resolve()
    if html is not None and not inside:
        check_out_file(html, option="--html")         # refused before simulating, not after
    vis = None
    if args.meshcat:                      # the viewer's address first: it is open while the run is simulated
        import meshcat

        vis = meshcat.Visualizer()
        print(f"meshcat viewer: {vis.url()} (the run is streamed there once simulated)", flush=True)
    if not args.quiet:
        first = "" if kernels_cached() else " (this first run also compiles nsmo's kernels, 10-20 s)"
        print(f"running '{sc.name}' on {sc.robot.name} ({sc.robot.n} joints), {sc.duration:g} s, protected and "
              f"unprotected{first} ...", flush=True)
    runs = run_experiment(sc, quiet=args.quiet)
    mark_kernels_cached()
    metrics = write_experiment(sc, runs, out, csv=args.csv, replay=html.name if inside else None, quiet=args.quiet,
                               figures=not args.no_figures)
    if html is not None and not inside:
        write_replay_html(sc.robot, run_replay(runs.protected, metrics), html, ball_radii=ball_radii(sc))
    print(summary_table(metrics))
    print(f"\nwrote {out}/: metrics.json, log.npz, gains.json{', log.csv' if args.csv else ''}"
          + ("" if args.no_figures else ", fig3_state.png ... fig7_trajectory.png")
          + (f"; replay {html}" if html is not None else ""))
    if args.meshcat:
        live_replay(sc.robot, run_replay(runs.protected, metrics), speed=args.speed, ball_radii=ball_radii(sc), vis=vis)
    return 0


def _sized_generic(args):
    """`generic-rope-ball --robot NAME`: the starter scenario of nsmo.sim.sizing for that robot."""
    from ._progress import Progress
    from .sim.sizing import generic_scenario

    def notify(rep):
        if not args.quiet:
            print(f"tau_s = {rep['tau_s']} N m; peak joint torques "
                  + ", ".join(f"{k} {v:.2f}" for k, v in rep["peak_ratio"].items()) + " times tau_s")

    if not args.quiet:
        print(f"sizing generic-rope-ball to {args.robot} (thresholds and events from its own simulation) ...", flush=True)
    return generic_scenario(args.robot, model=args.model, protection=args.thresholds, strategy=args.strategy,
                            progress=Progress("sizing", quiet=args.quiet), notify=notify)


def _cmd_new_scenario(args) -> int:
    from pathlib import Path

    from ._files import atomic_write_text
    from ._progress import Progress
    from .report.folder import check_out_file
    from .sim.sizing import scenario_file_name, size_scenario, starter_scenario_toml

    out = check_out_file(args.out or scenario_file_name(args.robot), force=args.force)
    sidecar = Path(args.robot).with_suffix(".toml")
    if args.robot.endswith(".urdf") and out.resolve() == sidecar.resolve():
        raise NsmoError(f"--out {out}: that is where {args.robot}'s sidecar is read from, so the scenario would be read as "
                        f"the robot's settings; name it otherwise, e.g. {sidecar.with_name(scenario_file_name(args.robot))}")
    doc, rep = size_scenario(args.robot, duration=args.duration, progress=Progress("sizing", quiet=args.quiet))
    atomic_write_text(out, starter_scenario_toml(doc, rep, out.parent))
    print(f"wrote {out}: tau_s = {rep['tau_s']} N m; rope and ball at "
          + ", ".join(f"{v:.2f}" for v in rep["peak_ratio"].values()) + f" times tau_s. Run: nsmo run --scenario {out}")
    return 0


def _cmd_estimate(args) -> int:
    from .detect import check_thresholds, estimate_log
    from .io import prepare_log
    from .model import load_robot
    from .report.folder import check_out_dir
    from .report.estimate import estimate_text, write_estimate

    robot = load_robot(args.robot)
    out = check_out_dir(args.out, inputs=input_paths(args))
    pp = flag_thresholds(args, robot.n)
    opts = observer_options(args, robot, pp.calibrated)           # the observer the thresholds were fitted with
    est = estimate_log(robot, prepare_log(args.log, robot, **log_options(args)), protection=pp, **opts,
                       **contact_options(args, robot))
    if args.thresholds:
        check_thresholds(args.thresholds, robot, dt=est.dt, gains=est.gains, encoder_resolution=opts["encoder_resolution"])
    print(estimate_text(robot, est.summary(), args.log))
    names = write_estimate(robot, est, out, html=args.html)
    print(f"wrote {out}/: {', '.join(names)}")
    return 0


def _cmd_excite(args) -> int:
    import numpy as np

    from ._checks import per_joint
    from .identify.excite import excite, sinusoid_condition, start_pose, write_trajectory
    from .model import load_robot
    from .report.folder import check_out_file
    from .report.identification import excitation_file, excitation_text

    robot = load_robot(args.robot)
    out = check_out_file(args.out, suffix=".csv", force=args.force, ours=excitation_file)
    q0 = None if args.pose is None else per_joint(per_joint_option(args.pose, "--pose"), robot.n)
    if args.pose is not None and (q0 is None or not np.isfinite(q0).all()):
        raise NsmoError(f"--pose {args.pose}: expected one or {robot.n} finite positions (rad or m), comma-separated")
    q0, moved = start_pose(robot, args.margin) if q0 is None else (q0, None)
    print(f"optimizing a {args.duration:g} s excitation of {robot.name} ({args.harmonics} harmonics, "
          f"at most {args.iterations} iterations) ...", flush=True)
    traj, cond = excite(robot, args.duration, harmonics=args.harmonics, q0=q0, max_excursion=args.max_excursion,
                        margin=args.margin, iterations=args.iterations, seed=args.seed)
    base = sinusoid_condition(robot, args.duration, q0=q0, max_excursion=args.max_excursion, margin=args.margin)
    write_trajectory(traj, robot.joint_names, out, rate=args.rate)
    print(excitation_text(robot, traj, cond, base, out, args.rate, moved=moved))
    return 0


def _cmd_identify(args) -> int:
    from .identify import identify, samples_from_log
    from .io import prepare_log
    from .model import load_robot
    from .report.folder import check_out_dir
    from .report.identification import drive_gains_text, report_table, write_identification

    robot = load_robot(args.robot)
    check_out_dir(args.out, inputs=input_paths(args))
    opts = log_options(args)

    def samples(paths):
        return [samples_from_log(p, cutoff=args.cutoff) for path in paths for p in prepare_log(path, robot, **opts)]

    ident_s = samples(args.logs)
    if args.drive_gains:                          # the gains from a known load (nsmo.identify.drive)
        print(drive_gains_text(robot, ident_s, samples(args.loaded or []), drive_load(args, robot), args.out))
        return 0
    valid_s = samples(args.validate) if args.validate else None
    print(f"identifying {robot.name} ({args.method}{', payload on ' + args.payload if args.payload else ''}) from "
          f"{sum(len(s) for s in ident_s)} samples (cutoff {ident_s[0].cutoff_hz:g} Hz, every {ident_s[0].step}) ...",
          flush=True)
    ident = identify(robot, ident_s, **identify_options(args))
    report = write_identification(robot, ident, ident_s, args.out, validation=valid_s)
    print(report_table(report, ident, args.out))
    return 0


def _cmd_calibrate(args) -> int:
    from .detect import calibrate, calibration_record, estimate_log, false_alarm_seconds
    from .io import prepare_log
    from .model import load_robot
    from .report.calibration import (calibration_report, calibration_text, check_thresholds_out, validation_line,
                                     write_calibration)

    robot = load_robot(args.robot)
    out = check_thresholds_out(args.out, force=args.force, inputs=input_paths(args))
    opts, obs = log_options(args), observer_options(args, robot)

    def estimates(paths):
        return [estimate_log(robot, prepare_log(p, robot, **opts), **obs) for p in paths]

    data = estimates(args.logs)
    cal = calibrate(data, quantile=args.quantile, margin=args.margin, allow_outliers=args.allow_outliers,
                    centre=args.centre, change=args.change)
    print(calibration_text(robot, cal, len(data), data[0].gains.name))
    validation = []
    for e, path in zip(estimates(args.validate) if args.validate else [], args.validate or []):
        fa = {kind: false_alarm_seconds(robot, e, cal.params(robot.n, dynamic=kind == "dynamic", strategy=0))
              for kind in ("static", "dynamic")}
        validation.append((path, float(len(e.t) * e.dt), fa))
        print(validation_line(*validation[-1]))
    for note in cal.notes:
        print(f"note: {note}")
    toml, report = write_calibration(out, robot, cal, args.logs, calibration_report(robot, cal, args.logs, validation),
                                     static=args.static, record=calibration_record(robot, data[0].dt, data[0].gains,
                                                                                   obs["encoder_resolution"]))
    print(f"wrote {toml} ([protection] table for a scenario, ProtectionParams.from_toml, nsmo estimate --thresholds) "
          f"and {report}")
    return 0


def _cmd_drive(args) -> int:
    from ._progress import Progress
    from .detect import check_thresholds
    from .live import Target, drive, open_arm
    from .model import load_robot
    from .report.folder import check_out_dir
    from .report.drive import drive_text, write_drive
    from .sim.reference import read_trajectory

    robot = load_robot(args.robot)
    out = check_out_dir(args.out, inputs=input_paths(args))
    pp = drive_protection(args, robot.n)
    opts = observer_options(args, robot, pp.calibrated)           # the observer the thresholds were fitted with
    if args.thresholds:
        check_thresholds(args.thresholds, robot, encoder_resolution=opts["encoder_resolution"])
    arm = open_arm(args.address, gravity_model=load_robot(args.arm_gravity) if args.arm_gravity else None)
    target = None
    if args.trajectory:
        ref = read_trajectory(args.trajectory, robot.joint_names, source=("--trajectory", args.trajectory))
        target = Target.from_reference(ref, float(ref.times[-1]), arm.dt, what=f"--trajectory {args.trajectory}")
    if args.duration is None and target is None:
        raise NsmoError("--hold needs --duration (seconds)")
    duration = args.duration if args.duration is not None else target.steps * arm.dt + 0.5
    poles = per_joint_option(args.poles, "--poles")
    if not (isinstance(poles, list) and len(poles) == 2 and all(p < 0 for p in poles)):
        raise NsmoError(f"--poles {args.poles}: expected two negative poles (rad/s), comma-separated")
    log = drive(arm, robot, target=target, duration=duration, protection=pp, progress=Progress("drive", quiet=args.quiet),
                poles=poles, **opts)
    inputs = {k: getattr(args, k) for k in ("address", "robot", "arm_gravity", "trajectory", "thresholds", "strategy",
                                            "counts", "bandwidth", "poles")}
    inputs["duration_s"] = duration
    metrics = write_drive(out, log, robot, inputs, html=not args.no_html)
    print(drive_text(metrics))
    print(f"wrote {out}/: log.csv, drive.npz, metrics.json, gains.json, inputs.json, figures"
          + ("" if args.no_html else ", replay.html"))
    return 0 if log.stop_reason == "end of the target" else 130 if log.stop_reason.startswith("signal") else 1


def _cmd_scenarios(args) -> int:
    from .report.experiment import scenario_listing

    sys.stdout.write(scenario_listing(args.show))
    return 0


def _cmd_sweep(args) -> int:
    from .report.sweep import write_sweep_report
    from .sweep import load_sweep, run_sweep, sweep_listing

    if args.list or args.report:
        print(sweep_listing() if args.list else write_sweep_report(args.report))
        return 0
    if args.sweep is None or args.out is None:
        raise NsmoError("give a sweep (a file, or a bundled name from `nsmo sweep --list`) and --out DIR")
    run = run_sweep(load_sweep(args.sweep), args.out, workers=args.workers, cluster=args.cluster, limit=args.limit,
                    quiet=args.quiet)
    print(write_sweep_report(run.folder, run))
    return 0


def _cmd_bench(args) -> int:
    from .report import bench

    for text in bench.bench_lines(quick=args.quick, with_quality=not args.no_quality, json_path=args.json):
        print(text, flush=True)
    return 0


COMMANDS = {"robots": _cmd_robots, "info": _cmd_info, "design": _cmd_design, "run": _cmd_run,
            "estimate": _cmd_estimate, "excite": _cmd_excite, "identify": _cmd_identify, "calibrate": _cmd_calibrate,
            "drive": _cmd_drive, "bench": _cmd_bench, "new-scenario": _cmd_new_scenario, "scenarios": _cmd_scenarios,
            "sweep": _cmd_sweep}


def main(argv: Sequence[str] | None = None) -> int:
    from ._terminal import command_session
    from .report import folder

    args = build_parser().parse_args(attach_negative_values(sys.argv[1:] if argv is None else list(argv)))
    folder.COMMAND = ["nsmo", *(sys.argv[1:] if argv is None else argv)]
    with command_session():
        try:
            return int(COMMANDS[args.command](args) or 0)
        except NsmoError as exc:
            print(f"nsmo: error: {exc}", file=sys.stderr)
            return 2
        except BrokenPipeError:  # output piped into e.g. `head`
            sys.stderr.close()
            return 0
        except KeyboardInterrupt:
            print("nsmo: interrupted", file=sys.stderr)
            return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
