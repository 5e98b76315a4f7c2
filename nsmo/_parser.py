"""The ``nsmo`` command line's arguments: one function per command, one per option group several commands share (the
observer's design, the reading of a log), and the helpers that turn parsed options into the library's arguments,
checked once for every command. :mod:`nsmo.cli` wires each command to its function."""

from __future__ import annotations

import argparse
import math

from .errors import NsmoError

__all__ = ["LMI_MAX_JOINTS", "attach_negative_values", "build_parser", "drive_protection", "flag_thresholds",
           "input_paths", "log_options", "observer_options", "per_joint_option"]

#: `nsmo design` solves the Appendix I LMI only up to this many joints (15 joints take about 10 s, 30 minutes).
LMI_MAX_JOINTS = 12


def _strategy(text: str):
    """``--strategy``: 0, 1, 2 or a reaction's name (:data:`nsmo.detect.REACTIONS`)."""
    from .detect import REACTIONS

    if text in ("0", "1", "2"):
        return int(text)
    if text in REACTIONS:
        return text
    raise argparse.ArgumentTypeError(f"expected 0, 1, 2 or one of {', '.join(REACTIONS)}, got {text!r}")


def _rate(high: float):
    """An argparse type: a finite rate in (0, high] Hz, else a named error (not a NaN, nor a rate nothing runs at)."""
    import math

    def convert(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            x = math.nan
        if not (math.isfinite(x) and 0 < x <= high):
            raise argparse.ArgumentTypeError(f"{text!r}: expected a rate in Hz in (0, {high:g}]")
        return x

    return convert


def _observer(p: argparse.ArgumentParser, gains: bool = True, counts=2**16) -> None:
    """--bandwidth, --counts (and --gains): the observer's design, checked by one helper (:func:`observer_options`).
    ``counts``: the default where the robot's sidecar has no ``encoder_counts`` (``None``: the arm's own)."""
    p.add_argument("--bandwidth", type=float, help="observer bandwidth, rad/s (default: the largest the rate and the "
                                                   "encoder carry)")
    fallback = "the arm's resolution" if counts is None else f"{counts}"
    p.add_argument("--counts", type=float,
                   help=f"encoder counts per revolution (default: the robot sidecar's encoder_counts, else {fallback})")
    p.set_defaults(counts_fallback=counts)
    if gains:
        p.add_argument("--gains", help="observer gains as JSON (e.g. the gains.json of an `nsmo run` folder)")


def _log(p: argparse.ArgumentParser) -> None:
    """The options that say how to read a log (estimate, identify, calibrate)."""
    p.add_argument("--rate", type=_rate(1e5),
                   help="resample to this rate, Hz (default: the log's median rate)")
    p.add_argument("--gaps", choices=["error", "split"], default="error",
                   help="a gap longer than --max-gap periods: refuse the log (default) or estimate the pieces apart")
    p.add_argument("--max-gap", type=float, default=5.0, help="longest tolerated interval, in periods (default 5)")
    p.add_argument("--stamps", choices=["auto", "regular", "measured"], default="auto",
                   help="jittered stamps of periodic samples: put the samples on the fitted grid when every stamp is "
                        "within 0.3 periods of it (auto, default), always (regular), or use the stamps as they are")
    p.add_argument("--topic", default="/joint_states", help="JointState topic of a bag (default /joint_states)")
    p.add_argument("--effort", choices=["tau", "current"], default="tau",
                   help="what a bag's effort field holds: joint torques (default) or motor currents")
    p.add_argument("--drive-gain", help="N m/A per joint (one number, or comma-separated), for logs of currents")
    p.add_argument("--torque-sign", help="+1/-1 per joint (comma-separated) from the logged torque to the URDF axis")
    p.add_argument("--columns", help="column map of a CSV not in nsmo's format, e.g. 't,q:1-6,current:13-18' (0-based), "
                                     "or a TOML file with a [columns] table")
    p.add_argument("--time-unit", choices=["s", "ms", "us", "ns"], help="unit of the CSV's time column (default s)")
    p.add_argument("--delimiter", choices=[",", ";", "tab"],
                   help="the CSV's cell separator (default: the first of , ; tab its first line holds)")
    p.add_argument("--run", choices=["protected", "unprotected"], default="protected",
                   help="which run of an `nsmo run` log.npz")


def _robot(p, **kw) -> None:
    p.add_argument("robot", help="catalog name or URDF path", **kw)


def _design(sub) -> None:
    p = sub.add_parser("design", help="design observer and controller gains and print eigenvalues, LMI, certified gamma")
    _robot(p)
    p.add_argument("--preset", choices=["recommended", "paper"], default="recommended",
                   help="recommended design (default) or the paper's Section IV gains")
    p.add_argument("--dt", type=float, default=1e-3, help="control period, s (default 0.001)")
    _observer(p, gains=False)
    p.add_argument("--lipschitz-samples", type=int, default=1000, help="samples for the Lipschitz estimate")
    p.add_argument("--no-lmi", action="store_true", help=f"skip the Appendix I LMI (skipped anyway above "
                                                         f"{LMI_MAX_JOINTS} joints)")
    p.add_argument("--json", action="store_true", help="print JSON")


def _run(sub) -> None:
    p = sub.add_parser("run", help="run a scenario with and without protection; write metrics, log and figures")
    p.add_argument("scenario", nargs="?", help="bundled scenario name (e.g. paper-2dof; see `nsmo scenarios`)")
    p.add_argument("--scenario", dest="scenario_file", help="a scenario TOML file")
    p.add_argument("--robot", help="run the scenario on another robot (catalog name or URDF path)")
    p.add_argument("--model", help="the model the observer and controller use (e.g. an identified URDF); "
                                   "the simulated arm stays the scenario's")
    p.add_argument("--thresholds", help="a TOML [protection] table (e.g. from nsmo calibrate) over the scenario's")
    p.add_argument("--strategy", type=_strategy, metavar="{0,1,2,stop0,stop1,stop2,retract,float,admittance}",
                   help="the reaction of the protected run, over the scenario's (docs/reactions.md)")
    p.add_argument("--out", help="output folder (default nsmo-run-<scenario>)")
    p.add_argument("--duration", type=float, help="override the scenario's duration, s")
    p.add_argument("--html", help="write the meshcat replay of the protected run here (default OUT/replay.html)")
    p.add_argument("--no-html", action="store_true", help="do not write the HTML replay")
    p.add_argument("--no-figures", action="store_true", help="do not draw Figs. 3-7 (metrics and logs only; with "
                                                             "--no-html, a run writes in a second instead of ~15)")
    p.add_argument("--meshcat", action="store_true", help="stream the protected run to a live meshcat viewer (prints its URL)")
    p.add_argument("--speed", type=float, default=1.0, help="playback speed of --meshcat (1 = real time)")
    p.add_argument("--csv", action="store_true", help="also write the protected run as a joint log, OUT/log.csv "
                                                      "(readable by `nsmo estimate`)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--clip-to-limits", action="store_true",
                   help="fit a reference or q0 that leaves the joint limits into them (with a warning) instead of refusing")


def _estimate(sub) -> None:
    p = sub.add_parser("estimate", help="run the observer and the flags offline over a recorded log (CSV, NPZ, ROS bag)")
    p.add_argument("log", help="the log: .csv (header t, q.<joint>, tau.<joint> or current.<joint>), .npz, "
                               "a ROS 1 .bag or a ROS 2 bag (folder, .db3, .mcap)")
    p.add_argument("--robot", required=True, help="catalog name or URDF path (its sidecar gives drive_gain, torque_sign)")
    p.add_argument("--out", required=True, help="output folder")
    _log(p)
    p.add_argument("--tau-s", help="flag thresholds, N m (one number, or comma-separated per joint; default 1)")
    p.add_argument("--thresholds", help="a TOML file with a [protection] table (e.g. from nsmo calibrate)")
    _observer(p)
    p.add_argument("--contact", choices=("push", "pull", "none"), default="push",
                   help="isolate each flagged interval's contact (link, point, force) as a push (default) or a pull "
                        "(a rope: encoders cannot tell which); none: not")
    p.add_argument("--capsules", type=float, metavar="RADIUS",
                   help="isolate contacts on capsules of this radius (m) between the joints, not on the URDF's "
                        "collision geometry")
    p.add_argument("--html", action=argparse.BooleanOptionalAction, default=True,
                   help="write the meshcat replay.html of the recorded motion (default: yes)")


def _excite(sub) -> None:
    p = sub.add_parser("excite", help="an excitation trajectory for identification (Fourier series, optimized)")
    _robot(p)
    p.add_argument("--duration", type=float, default=20.0, help="period of the trajectory, s (default 20)")
    p.add_argument("--harmonics", type=int, default=5, help="harmonics per joint (default 5)")
    p.add_argument("--out", required=True, help="CSV file to write (t, q.<joint>, v.<joint>, a.<joint>)")
    p.add_argument("--pose", help="start and end pose, comma-separated per joint (default the neutral pose)")
    p.add_argument("--max-excursion", type=float, default=1.0, help="largest distance from the pose, rad or m (default 1)")
    p.add_argument("--margin", type=float, default=0.1, help="fraction of the limits kept free (default 0.1)")
    p.add_argument("--rate", type=_rate(10_000), default=1000.0,
                   help="sample rate of the CSV, Hz (default 1000)")
    p.add_argument("--iterations", type=int, default=60, help="largest number of optimizer iterations (default 60)")
    p.add_argument("--seed", type=int, default=0, help="seed of the optimizer's starting point (default 0)")
    p.add_argument("--force", action="store_true", help="replace an existing file nsmo excite did not write")


def _fit(sub, name: str, what: str, logs: str, robot: str, out: str, validate: str):
    """A command that fits something to logs (identify, calibrate): its logs, model, output and held-out logs."""
    p = sub.add_parser(name, help=what)
    p.add_argument("logs", nargs="+", help=logs)
    p.add_argument("--robot", required=True, help=robot)
    p.add_argument("--out", required=True, help=out)
    p.add_argument("--validate", nargs="+", help=validate)
    return p


def _identify(sub) -> None:
    p = _fit(sub, "identify", "identify the arm's dynamics (or a payload) from logs; write URDF + sidecar",
             "logs of an excitation (stacked)", "the nominal robot (catalog name or URDF path)", "output folder",
             "logs of another motion, to measure the prediction on")
    p.add_argument("--method", choices=["ols", "wls", "consistent"], default="consistent",
                   help="least squares, weighted, or physically consistent (SDP; default)")
    p.add_argument("--payload", metavar="FRAME", help="identify only a load attached to this frame (the arm known)")
    p.add_argument("--load-friction", action="store_true",
                   help="fit friction that grows with the torque each joint carries (mu |tau| tanh(v/v_c)); with "
                        "--payload also the Coulomb change the load brings")
    p.add_argument("--stribeck", type=float, metavar="V_S",
                   help="fit static friction above Coulomb's too, a Stribeck term exp(-(v/V_S)^2) tanh(v/v_c) "
                        "(rad/s; the whole arm only)")
    p.add_argument("--coulomb-velocity", metavar="V_C",
                   help="smoothing velocity v_c of the Coulomb term tanh(v/v_c) to fit with, rad/s: one, one per "
                        "joint (comma-separated), or 'auto' (each joint's chosen from the logs); the identified "
                        "model keeps it (default: the robot's; the whole arm only)")
    p.add_argument("--stick-lead", metavar="T_S",
                   help="fit the Coulomb level with the stick-slip law sat((v + T_S a)/v_c) instead of tanh(v/v_c) "
                        "(Karnopp; a the forward difference of the logged velocity, so in the prediction only: the "
                        "model keeps tanh): T_S in s, one, one per joint, or 'auto'; with --coulomb-velocity auto "
                        "both are chosen per joint (logs with velocity columns; the whole arm only)")
    p.add_argument("--no-offsets", dest="offsets", action="store_false",
                   help="fit no constant torque offset per joint (they are in the prediction, not in the model: "
                        "leave them out where the logged torque has none, e.g. a commanded torque)")
    p.add_argument("--cutoff", type=float, help="low-pass cutoff of the data, Hz (default min(20, rate/10))")
    p.add_argument("--drive-gains", action="store_true",
                   help="identify the drive gains instead, from LOGS (unloaded) and --loaded logs with a known load "
                        "(docs/bringup.md); writes a sidecar with drive_gain")
    p.add_argument("--loaded", nargs="+", metavar="LOG", help="logs with the known load (for --drive-gains)")
    p.add_argument("--load-mass", type=float, help="the known load's mass, kg (for --drive-gains)")
    p.add_argument("--load-frame", help="the frame it is attached to (default the end effector)")
    p.add_argument("--load-com", help="its centre of mass in that frame, x,y,z m (default 0,0,0)")
    p.add_argument("--load-inertia", help="its inertia about the centre of mass, Ixx,Iyy,Izz kg m^2 (default 0)")
    _log(p)


def _calibrate(sub) -> None:
    p = _fit(sub, "calibrate", "fit flag thresholds (static and dynamic) to contact-free logs",
             "contact-free logs (as for nsmo estimate)", "the model the observer uses (e.g. an identified URDF)",
             "TOML file to write (a [protection] table); a .json report beside it",
             "held-out contact-free logs: false alarms of the thresholds")
    p.add_argument("--quantile", type=float, default=0.999, help="quantile of |tau_d_hat| for static thresholds")
    p.add_argument("--margin", type=float, default=1.5, help="safety margin (default 1.5)")
    p.add_argument("--static", action="store_true", help="write the static thresholds (default: the dynamic ones)")
    p.add_argument("--change", action="store_true",
                   help="also fit the change detector (tau_c, a baseline that follows slow offsets, 1 s): catches "
                        "fast pushes far below the absolute band (docs/bringup.md)")
    p.add_argument("--centre", action="store_true",
                   help="centre the dynamic band on the fitted offset and friction: far more sensitive on loaded joints, "
                        "for motions no faster than the logs' (default: a band about zero)")
    p.add_argument("--allow-contacts", "--allow-outliers", dest="allow_outliers", action="store_true",
                   help="fit even where a log looks like it holds a contact (refused by default, with its time)")
    p.add_argument("--force", action="store_true", help="replace existing files nsmo calibrate did not write")
    _observer(p)
    _log(p)


def _drive(sub) -> None:
    p = sub.add_parser("drive", help="drive an arm at its own rate under protection (a trajectory, or hold a pose); "
                                     "record it")
    p.add_argument("address", help="franka://HOST (a Franka arm through pylibfranka) or sim://SCENARIO[?options]")
    p.add_argument("--robot", required=True, help="the model (an identified URDF, ideally), with the arm's joints")
    p.add_argument("--out", required=True, help="output folder (log.csv, metrics.json, figures, replay.html)")
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--trajectory", help="a CSV t, q.<joint> [v.<joint>, a.<joint>] (what nsmo excite writes)")
    what.add_argument("--hold", action="store_true", help="hold the arm's pose (while something pushes it)")
    p.add_argument("--duration", type=float, help="seconds on the robot's clock (default: the trajectory and 0.5 s)")
    p.add_argument("--thresholds", help="a TOML [protection] table (e.g. from nsmo calibrate)")
    p.add_argument("--strategy", type=_strategy, default=1, metavar="{0,1,2,stop0,stop1,stop2,retract,float,admittance}",
                   help="0 flags only, 1 torque bounds (default), 2 trajectory change, or a reaction of "
                        "docs/reactions.md (stop categories 0-2, retract, float, admittance)")
    p.add_argument("--arm-gravity", metavar="URDF", help="the model the arm compensates its weight with, where it is not "
                                                         "libfranka's own (franka-sim: the URDF it serves)")
    p.add_argument("--poles", default="-40,-80", help="the controller's two poles, rad/s (default -40,-80: stiff "
                                                      "enough that a load the model lacks costs millimetres)")
    _observer(p, counts=None)
    p.add_argument("--no-html", action="store_true", help="do not write the HTML replay")
    p.add_argument("--quiet", action="store_true", help="no progress line")


def _catalog(sub) -> None:
    """robots, info."""
    p = sub.add_parser("robots", help="list the robots load_robot() accepts")
    p.add_argument("--check", action="store_true", help="load each robot and print its number of joints")
    p = sub.add_parser("info", help="print a robot's joints, limits, parameters and M, G at q = 0")
    _robot(p)


def _sweep(sub) -> None:
    p = sub.add_parser("sweep", help="Monte Carlo sweep: many simulated collisions, three observers on the same "
                                     "readings, detection-rate curves (docs/sweeps.md)")
    p.add_argument("sweep", nargs="?", help="a sweep file, or a bundled sweep's name (--list)")
    p.add_argument("--out", help="the sweep folder: new, empty, or holding this sweep (it resumes)")
    p.add_argument("--workers", type=int, help="local processes (default: every core)")
    p.add_argument("--cluster", metavar="ADDRESS", help="a Dask scheduler's address (tcp://host:port): run there")
    p.add_argument("--limit", type=int, metavar="N", help="only the first N runs")
    p.add_argument("--list", action="store_true", help="list the bundled sweeps")
    p.add_argument("--report", metavar="DIR", help="only write the report of the sweep folder DIR again")
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def _tools(sub) -> None:
    """bench, new-scenario, scenarios."""
    p = sub.add_parser("bench", help="speed of the control cycle and detection quality against the momentum observer")
    p.add_argument("--json", help="write the figures to this JSON file")
    p.add_argument("--quick", action="store_true", help="fewer repetitions, 2^16 encoders only")
    p.add_argument("--no-quality", action="store_true", help="speed only")
    p = sub.add_parser("new-scenario", help="write a starter scenario sized to a robot (thresholds, events, limits)")
    _robot(p)
    p.add_argument("--out", help="TOML file to write (default ROBOT-scenario.toml here; never ROBOT.toml, the name of a "
                                 "URDF's sidecar)")
    p.add_argument("--duration", type=float, default=7.0, help="duration, s (default 7: rope at 2 s, ball at 5 s)")
    p.add_argument("--force", action="store_true", help="replace an existing file")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p = sub.add_parser("scenarios", help="list the bundled scenarios")
    p.add_argument("--show", metavar="NAME", help="print a bundled scenario's TOML file (to copy and edit)")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; ``args.command`` names the one given."""
    from . import __version__

    parser = argparse.ArgumentParser(prog="nsmo", description="Sensorless protective control of manipulators "
                                                              "(sliding mode observer).")
    parser.add_argument("--version", action="version", version=f"nsmo {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for add in (_catalog, _design, _run, _estimate, _excite, _identify, _calibrate, _drive, _sweep, _tools):
        add(sub)
    return parser


# ---------------------------------------------------------------------------- parsed options → arguments


def drive_load(args, robot) -> dict:
    """``--loaded``, ``--load-mass``, ``--load-frame``, ``--load-com``, ``--load-inertia`` of ``nsmo identify
    --drive-gains``, checked: the known load as a payload table."""
    if not args.loaded or args.load_mass is None:
        raise NsmoError("--drive-gains needs --loaded LOG... (logs with the known load) and --load-mass KG")
    if not (math.isfinite(args.load_mass) and args.load_mass > 0):
        raise NsmoError(f"--load-mass {args.load_mass}: expected a positive mass in kg")
    load = {"frame": args.load_frame or robot.end_effector, "mass": float(args.load_mass)}
    for key, text in (("com", args.load_com), ("inertia", args.load_inertia)):
        if text is not None:
            vals = per_joint_option(text, f"--load-{key}")
            if not isinstance(vals, list) or len(vals) != 3:
                raise NsmoError(f"--load-{key} {text!r}: expected three comma-separated numbers")
            load[key] = vals
    return load


def per_joint_option(text: str | None, option: str):
    """A number, or comma-separated numbers, from the command line (None stays None)."""
    if text is None:
        return None
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError:
        raise NsmoError(f"{option} {text!r}: expected a number or comma-separated numbers, one per joint") from None
    return vals[0] if len(vals) == 1 else vals


def observer_options(args, robot, calibrated: dict | None = None) -> dict:
    """``--bandwidth``, ``--counts`` (and ``--gains`` where the command has it), checked once for every command:
    the keyword arguments of the observer's design (:func:`nsmo.detect.estimate_log`). The encoder counts are
    ``--counts``, else the robot sidecar's ``encoder_counts``, else the command's default. With neither
    ``--bandwidth`` nor ``--counts``, the observer a thresholds file was calibrated with (``calibrated``, its
    ``[calibrated]`` record) is the one designed: thresholds hold for that observer only."""
    import numpy as np

    if args.counts is not None and not args.counts >= 4:
        raise NsmoError(f"--counts {args.counts:g}: expected at least 4 encoder counts per revolution")
    if args.bandwidth is not None and not args.bandwidth > 0:
        raise NsmoError(f"--bandwidth {args.bandwidth:g}: expected a positive bandwidth in rad/s")
    rec = calibrated if (calibrated and args.bandwidth is None and args.counts is None
                         and getattr(args, "gains", None) is None) else {}
    counts = next((c for c in (args.counts, rec.get("encoder_counts"), robot.encoder_counts, args.counts_fallback)
                   if c is not None), None)
    opts = {"bandwidth": args.bandwidth if "bandwidth_rad_s" not in rec else float(rec["bandwidth_rad_s"]),
            "encoder_resolution": None if counts is None else 2 * np.pi / counts}
    if getattr(args, "gains", None) is not None:
        from .design import ObserverGains

        opts["gains"] = ObserverGains.from_json(args.gains, key="observer")
    return opts


def identify_options(args) -> dict:
    """``identify``'s method, payload and friction terms from the options of ``nsmo identify``."""
    vc, ts = args.coulomb_velocity, args.stick_lead
    return dict(method=args.method, payload=args.payload, load_friction=args.load_friction,
                stribeck_velocity=args.stribeck,
                coulomb_velocity=vc if vc in (None, "auto") else per_joint_option(vc, "--coulomb-velocity"),
                stick_lead=ts if ts in (None, "auto") else per_joint_option(ts, "--stick-lead"), offsets=args.offsets)


def contact_options(args, robot) -> dict:
    """``estimate_log``'s contact and surface from ``--contact`` and ``--capsules``."""
    from .model.surface import ContactSurface

    surface = None if args.capsules is None else ContactSurface.capsules(robot, args.capsules)
    return {"contact": None if args.contact == "none" else args.contact, "surface": surface}


def log_options(args) -> dict:
    """The log-reading options shared by estimate, identify and calibrate."""
    return dict(rate=args.rate, gaps=args.gaps, max_gap=args.max_gap, stamps=args.stamps,
                drive_gain=per_joint_option(args.drive_gain, "--drive-gain"),
                torque_sign=per_joint_option(args.torque_sign, "--torque-sign"),
                columns=args.columns, topic=args.topic, run=args.run, time_unit=args.time_unit, effort=args.effort,
                delimiter="\t" if args.delimiter == "tab" else args.delimiter)


def flag_thresholds(args, n: int):
    """The flag's parameters of ``estimate``: ``--thresholds FILE`` or ``--tau-s``, flags only (strategy 0)."""
    from .detect import ProtectionParams
    from .errors import ConfigError

    tau_s = per_joint_option(args.tau_s, "--tau-s")
    if args.thresholds and tau_s is not None:
        raise NsmoError("give either --tau-s or --thresholds, not both")
    if args.thresholds:
        return ProtectionParams.from_toml(args.thresholds, n=n, strategy=0)
    try:
        return ProtectionParams(n=n, strategy=0, **({} if tau_s is None else {"tau_s": tau_s}))
    except ConfigError as exc:
        raise NsmoError(f"--tau-s {args.tau_s}: {exc.expected}") from None


def drive_protection(args, n: int):
    """The reaction of ``drive``: ``--thresholds FILE`` (its table) with ``--strategy`` over it, or the defaults. A
    live arm has no simulator to tell Strategy 2 the obstacle's side: unless the table names ``phi_p``, it is the side
    of the contact isolated from τ̂_d (``phi_p = "isolated"``), not the constant default, which may point into the
    obstacle."""
    from pathlib import Path

    from ._toml import load_toml
    from .detect import ProtectionParams

    pp = (ProtectionParams.from_toml(args.thresholds, n=n, strategy=args.strategy) if args.thresholds
          else ProtectionParams(n=n, strategy=args.strategy))
    named = args.thresholds and "phi_p" in load_toml(Path(args.thresholds)).get("protection", {})
    return pp.replace(phi_p="isolated") if pp.strategy == 2 and not named else pp


#: The arguments that name input files (a robot or model may be a catalog name: only existing paths count).
_INPUTS = ("log", "logs", "validate", "robot", "model", "scenario_file", "thresholds", "gains", "columns", "trajectory",
           "arm_gravity")


def input_paths(args) -> list[str]:
    """Every input file a command was given (what its output must not overwrite or hold)."""
    out = []
    for key in _INPUTS:
        value = getattr(args, key, None)
        out += [] if value is None else [str(v) for v in (value if isinstance(value, list) else [value])]
    return out


#: Options whose value is a comma-separated list that may start with a minus sign (``--torque-sign -1,1``).
_LIST_OPTIONS = ("--torque-sign", "--poles", "--pose", "--tau-s", "--drive-gain")


def attach_negative_values(argv: list[str]) -> list[str]:
    """``--torque-sign -1,1`` as ``--torque-sign=-1,1``: argparse takes a value that starts with a minus sign and is
    not a plain number for an option, and refuses the documented spelling."""
    import re

    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in _LIST_OPTIONS and i + 1 < len(argv) and re.match(r"^-[\d.]", argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out
