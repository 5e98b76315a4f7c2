"""Benchmarks behind ``nsmo bench``: speed of the control cycle, and detection quality against the momentum observer.

Speed (wall-clock, so machine-dependent; medians of many repetitions):

* one observer update, one controller update, one whole control cycle (observer +
  protection + controller + torque bounds, :class:`nsmo.ControlCycle`) in microseconds:
  while no flag is up (``cycle_us``, and its 99th percentile ``cycle_p99_us``: the jitter
  a 1 kHz loop sees) and while the protection reacts (``cycle_reacting_us``);
* in the same process, the Pinocchio calls such a cycle cannot avoid (forward dynamics,
  mass matrix, nonlinear effects), and the ratio cycle / unavoidable; and the same quiet period
  through the objects' public methods called in turn (``public_path_us``: what the fused cycle saves);
* the real-time factor of ``nsmo run paper-2dof`` (one protected run, simulated seconds
  per wall second, plant integration and logging included).

Detection quality (deterministic): the paper-2dof scenario is run once per encoder
setting without protection, with the recommended observer in the loop, and its encoder
readings and torques are logged; every observer compared then runs on exactly those
readings and torques. Flags use the scenario's thresholds. Per observer and encoder:
detection latency per event, false-alarm time, RMS error of τ̂_d, and its standard
deviation while no event acts (quiet-time noise).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pinocchio as pin

__all__ = ["bench_lines", "machine", "quality", "quality_grid", "quality_tables", "realtime_factor", "speed", "speed_table", "write_bench"]


def _times_us(fn, repeats: int) -> np.ndarray:
    for _ in range(min(200, repeats)):
        fn()
    ts = np.empty(repeats)
    clock = time.perf_counter
    for i in range(repeats):
        t0 = clock()
        fn()
        ts[i] = clock() - t0
    return ts * 1e6


def _median_us(fn, repeats: int) -> float:
    return float(np.median(_times_us(fn, repeats)))


def speed(robots=("paper_2dof", "ur5", "panda"), repeats: int = 5000) -> dict:
    """Microseconds per observer update, controller update, cycle, and the unavoidable Pinocchio calls."""
    from ..control import ControlCycle
    from ..detect import ProtectionParams
    from ..design import design_controller, design_observer
    from ..estimation import MomentumObserver
    from ..model import load_robot

    out = {}
    dt = 1e-3
    for name in robots:
        robot = load_robot(name)
        n = robot.n
        og = design_observer(robot, dt)
        cg = design_controller(robot, og)
        # Two cycles: one whose thresholds are never reached (the everyday cycle), one that
        # reacts at every step (Strategy 2 with Table I and the bounds: the worst case). The
        # latter is fed a blocked arm: the reference is 0.05 rad away and the reading does not
        # move, so τ̂_d holds the arm back and the flags stay up.
        quiet = ControlCycle(robot, og, cg, ProtectionParams(n=n, tau_s=1e9), dt)
        react = ControlCycle(robot, og, cg, ProtectionParams(n=n, tau_s=1e-9, hold=1e9), dt)
        obs, ctl = quiet.observer, quiet.controller
        mom = MomentumObserver(robot, 50.0, dt)
        rng = np.random.default_rng(0)
        q = robot.random_configuration(rng, margin=0.1)
        u = rng.normal(size=n)
        obs.update(q, u)
        mom.update(q, u)
        est = obs.update(q, u)
        xd, xdd = np.concatenate([q, np.zeros(n)]), np.zeros(2 * n)
        zeros = np.zeros(n)
        for _ in range(50):
            react.step(q, q + 0.05, zeros, zeros)
        if react.protection.mode != "react":
            raise RuntimeError(f"{name}: the reacting benchmark cycle does not react")
        m, d = robot.model, robot.model.createData()
        v = rng.normal(size=n)

        def unavoidable():
            pin.aba(m, d, q, v, u)
            pin.crba(m, d, q)
            pin.nonLinearEffects(m, d, q, v)

        public_path = _public_path(robot, og, cg, dt, q, u)
        cycle_ts = _times_us(lambda: quiet.step(q, q, zeros, zeros), repeats)
        row = {
            "n": n,
            "observer_us": _median_us(lambda: obs.update(q, u), repeats),
            "controller_us": _median_us(lambda: ctl.update(0.0, xd, xdd, est, q), repeats),
            "momentum_observer_us": _median_us(lambda: mom.update(q, u), repeats),
            "cycle_us": float(np.median(cycle_ts)),
            "cycle_p99_us": float(np.percentile(cycle_ts, 99)),
            "cycle_reacting_us": _median_us(lambda: react.step(q, q + 0.05, zeros, zeros), repeats),
            "pinocchio_us": _median_us(unavoidable, repeats),
            "public_path_us": _median_us(public_path, repeats),
        }
        row["ratio"] = row["cycle_us"] / row["pinocchio_us"]
        out[name] = row
    return out


def _public_path(robot, og, cg, dt, q, u):
    """The same quiet period through the objects' public methods, each checking its input and returning copies
    (observer update, protection reference, controller update, bounds, effort limits): what the fused
    :class:`~nsmo.ControlCycle` saves, side by side in the same run."""
    from ..control.controller import SlidingModeController
    from ..control.reaction import Protection
    from ..detect import ProtectionParams
    from ..estimation import SlidingModeObserver

    n = robot.n
    obs, ctl = SlidingModeObserver(robot, og, dt), SlidingModeController(robot, cg, dt)
    prot = Protection(ProtectionParams(n=n, tau_s=1e9), dt, tau_max=robot.tau_max)
    zeros, lim = np.zeros(n), np.where(np.isfinite(robot.tau_max), robot.tau_max, 1e9)
    obs.update(q, u)

    def period():
        e = obs.update(q, u)
        ref = prot.reference(q, zeros, zeros, q, e, None, u)
        uc = ctl.update(0.0, np.concatenate([ref.q_d, ref.v_d]), np.concatenate([ref.v_d, ref.a_d]), e, q)
        return np.clip(prot.limit(uc, e, ref.flags), -lim, lim)

    return period


def realtime_factor() -> float:
    """Simulated seconds per wall second of one protected ``paper-2dof`` run."""
    from ..sim import load_scenario, run_scenario

    sc = load_scenario("paper-2dof")
    log = run_scenario(sc, protected=True)
    return sc.duration / log.wall_time_s


def _replay(observer, y, u):
    n = y.shape[1]
    out = np.zeros_like(y)
    prev = np.zeros(n)
    for k in range(y.shape[0]):
        out[k] = observer.update(y[k], prev).tau_d
        prev = u[k]
    return out


def quality(*, encoders=(2**16, 2**20), noise_std: float = 1e-4, momentum_gains=(20.0, 50.0, 100.0),
            duration: float | None = None) -> list[dict]:
    """Rows ``{observer, encoder_counts, noise_std_rad, metric, value}`` (see the module docstring)."""
    from ..design import ObserverGains, design_observer
    from ..estimation import MomentumObserver, SlidingModeObserver
    from ..sim import load_scenario, run_scenario
    from .metrics import EVENT_MARGIN_S, WARMUP_S, event_windows

    rows = []
    for counts in encoders:
        for noise in (0.0, noise_std):
            sc = load_scenario("paper-2dof")
            sc = sc.replace(encoder_counts=counts, **({} if duration is None else {"duration": duration}))
            robot, dt, n = sc.robot, sc.dt, sc.robot.n
            scenario_gains = sc.observer          # the scenario's observer (ω = 200 rad/s) runs the loop
            default_gains = design_observer(robot, dt, encoder_resolution=2 * np.pi / counts, noise_std=noise)
            log = run_scenario(sc, protected=False, encoder_noise=noise)
            S = log.signals
            y, u, tau, t = S["y"], S["u"], S["tau_d"], S["t"]
            pp = sc.protection
            margin = int(round(EVENT_MARGIN_S / dt))
            wins = [(name, w[0], min(w[1] + margin, len(t) - 1))
                    for name, w in zip(log.event_names, event_windows(log)) if w is not None]
            inside = np.zeros(len(t), dtype=bool)
            for _, a, c in wins:
                inside[a:c + 1] = True
            quiet = ~inside & (t >= WARMUP_S)
            candidates = [
                ("SMO paper preset", SlidingModeObserver(robot, ObserverGains.paper(n), dt)),
                (f"SMO {default_gains.name}", SlidingModeObserver(robot, default_gains, dt)),
                (f"SMO {scenario_gains.name}", SlidingModeObserver(robot, scenario_gains, dt)),
            ] + [(f"momentum K={k:g}", MomentumObserver(robot, k, dt)) for k in momentum_gains]
            for name, obs in candidates:
                est = _replay(obs, y, u)
                flag = pp.flag(dt)
                flags = np.array([flag.update(e).any() for e in est])
                base = {"observer": name, "encoder_counts": int(counts), "noise_std_rad": noise}
                for event, a, c in wins:
                    hit = np.nonzero(flags[a:c + 1])[0]
                    rows.append({**base, "metric": f"latency_ms:{event}",
                                 "value": float(hit[0] * dt * 1e3) if len(hit) else None})
                rows.append({**base, "metric": "false_alarm_s", "value": float((flags & quiet).sum() * dt)})
                rows.append({**base, "metric": "tau_d_rms_Nm", "value": float(np.sqrt(((est - tau)[t >= WARMUP_S] ** 2).mean()))})
                rows.append({**base, "metric": "quiet_std_Nm", "value": float(est[quiet].std(axis=0).max())})
    return rows


def bench_lines(*, quick: bool = False, with_quality: bool = True, json_path=None):
    """``nsmo bench``: its lines as each part is measured (the speed table, the simulation's real-time factor, the
    detection-quality tables), and the JSON file written last."""
    yield "speed (median of many repetitions, microseconds) ..."
    sp = speed(repeats=2000 if quick else 5000)
    yield speed_table(sp)
    rtf = realtime_factor()
    sp.setdefault("paper_2dof", {})["realtime_factor"] = rtf
    yield f"real-time factor of `nsmo run paper-2dof` (one protected run): {rtf:.1f}\n"
    rows = []
    if with_quality:
        yield "detection quality on paper-2dof (same encoder readings for every observer) ..."
        rows = quality(encoders=(2**16,) if quick else (2**16, 2**20))
        yield quality_tables(rows)
    if json_path:
        yield f"\nwrote {write_bench(json_path, sp, rows)}"


def speed_table(sp: dict) -> str:
    """The speed figures of :func:`speed` as ``nsmo bench`` prints them, microseconds."""
    cols = (("robot", 12, None), ("n", 2, "n"), ("observer", 9, "observer_us"), ("controller", 10, "controller_us"),
            ("cycle", 8, "cycle_us"), ("reacting", 9, "cycle_reacting_us"), ("pinocchio", 9, "pinocchio_us"),
            ("ratio", 6, "ratio"), ("public path", 11, "public_path_us"), ("momentum obs.", 13, "momentum_observer_us"))
    fmt = {"n": "d", "pinocchio_us": ".2f"}
    lines = [" ".join(f"{h:{w}s}" if key is None else f"{h:>{w}s}" for h, w, key in cols)]
    for name, r in sp.items():
        lines.append(" ".join(f"{name:{w}s}" if key is None else f"{r[key]:{w}{fmt.get(key, '.1f')}}"
                              for h, w, key in cols))
    return "\n".join(lines)


def quality_grid(rows: list):
    """The detection-quality rows of :func:`quality` as one table per encoder setting: yields ``(counts, noise,
    observers, [(metric, [value per observer]), ...])`` (the value ``None`` where an event was not detected)."""
    for counts, noise in sorted({(r["encoder_counts"], r["noise_std_rad"]) for r in rows}):
        sel = [r for r in rows if r["encoder_counts"] == counts and r["noise_std_rad"] == noise]
        observers = list(dict.fromkeys(r["observer"] for r in sel))
        table = [(m, [next(r["value"] for r in sel if r["observer"] == o and r["metric"] == m) for o in observers])
                 for m in dict.fromkeys(r["metric"] for r in sel)]
        yield counts, noise, observers, table


def quality_tables(rows: list) -> str:
    """The detection-quality rows of :func:`quality`, one table per encoder setting, one column per observer."""
    lines = []
    for counts, noise, observers, table in quality_grid(rows):
        width = max(22, *(len(o) for o in observers))
        lines += ["", f"encoder 2^{int(round(np.log2(counts)))} counts/rev, noise {noise:g} rad",
                  f"{'metric':28s} " + " ".join(f"{o:>{width}s}" for o in observers)]
        for m, vals in table:
            lines.append(f"{m[:28]:28s} " + " ".join(f"{'-' if v is None else f'{v:.3g}':>{width}s}" for v in vals))
    return "\n".join(lines)


def machine() -> dict:
    """What the speed figures were measured on: CPU model and cores, system, Python and the packages that set them."""
    import os
    import platform
    from importlib.metadata import version

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), cpu)
    except OSError:
        pass
    return {"cpu": cpu, "processor": platform.processor() or platform.machine(), "cores": os.cpu_count(),
            "system": platform.platform(), "python": platform.python_version(),
            "versions": {p: version(p) for p in ("nsmo", "pin", "numpy", "numba")}}


def write_bench(path, sp: dict, rows: list) -> Path:
    """The figures as JSON, with the machine they were measured on (written whole or not at all)."""
    import json

    from .._files import atomic_write_text

    doc = {"machine": machine(), "speed": sp, "quality": rows}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_text(path, json.dumps(doc, indent=2))
