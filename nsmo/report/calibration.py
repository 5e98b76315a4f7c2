"""The outputs of ``nsmo calibrate``: the ``[protection]`` TOML, its JSON report beside it, and the table it prints.

* ``<out>.toml`` — the thresholds as a ``[protection]`` table (static or dynamic), readable by
  :meth:`nsmo.ProtectionParams.from_toml`, a scenario's ``--thresholds`` and ``nsmo estimate --thresholds``;
* ``<out>.json`` — the data's duration, quantile and margin, the peak |τ̂_d|, typical motion, both sets of
  thresholds, the smallest detectable disturbance, the false alarms on held-out logs, notes.

Both are written whole or not at all (:func:`nsmo._files.atomic_write_text`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._files import atomic_write_text
from .._toml import dumps
from .folder import check_out_file, first_line_has

__all__ = ["SIGNATURE", "calibration_report", "calibration_text", "check_thresholds_out", "validation_line",
           "write_calibration"]


def calibration_report(robot, cal, logs, validation=()) -> dict:
    """The JSON report of a :class:`~nsmo.detect.Calibration` on ``logs``; ``validation``: (log, duration s,
    {"static": s, "dynamic": s} of false alarms) per held-out log."""
    report = {"robot": robot.name, "logs": [str(p) for p in logs], "duration_s": cal.duration,
              "quantile": cal.quantile, "margin": cal.margin, "peak_tau_d_hat": cal.peak.tolist(),
              "typical_speed": cal.typical_speed.tolist(), "typical_acceleration": cal.typical_acceleration.tolist(),
              "static": {"tau_s": cal.tau_s.tolist()}, "dynamic": cal.table(dynamic=True),
              "smallest_detectable": cal.detectable(), "notes": cal.notes}
    if validation:
        report["validation"] = [{"log": str(log), "duration_s": dur, "false_alarm_s": fa} for log, dur, fa in validation]
    return report


def calibration_text(robot, cal, n_logs: int, observer_name: str) -> str:
    """What ``nsmo calibrate`` prints: the data, and per joint the peak, both sets of thresholds and what they
    detect at the data's typical motion."""
    det = cal.detectable()
    lines = [f"calibrated on {cal.duration:.3g} s of contact-free data ({n_logs} log(s)), quantile {cal.quantile:g}, "
             f"margin {cal.margin:g}; observer {observer_name}",
             f"{'joint':24s} {'peak |tau_d_hat|':>16s} {'static tau_s':>12s} {'tau_0':>8s} {'c_v':>8s} {'c_a':>8s} "
             f"{'c_u':>8s} {'b_0':>8s} {'b_c':>8s} {'b_v':>8s} {'at typical motion':>17s}"]
    for i, j in enumerate(robot.joint_names):
        lines.append(f"{j:24s} {cal.peak[i]:16.4g} {cal.tau_s[i]:12.4g} {cal.tau_0[i]:8.4g} {cal.c_v[i]:8.4g} "
                     f"{cal.c_a[i]:8.4g} {cal.c_u[i]:8.4g} {cal.b_0[i]:8.4g} {cal.b_c[i]:8.4g} {cal.b_v[i]:8.4g} "
                     f"{det['dynamic_at_typical_motion'][i]:13.4g} {robot.units[i]['tau']}")
    return "\n".join(lines)


def validation_line(log, duration: float, fa: dict) -> str:
    """One held-out log's false alarms, as ``nsmo calibrate --validate`` prints them."""
    return (f"validation {log}: false alarms {fa['static']:.3f} s (static), {fa['dynamic']:.3f} s (dynamic) "
            f"in {duration:.3g} s")


#: The first line of every thresholds file and report ``nsmo calibrate`` writes (how it knows its own files).
SIGNATURE = "nsmo calibrate"


def _ours(path: Path) -> bool:
    return first_line_has(path, SIGNATURE) or (path.suffix == ".json" and first_line_has(path, "{") and
                                               f'"written_by": "{SIGNATURE}"' in path.read_text(errors="replace"))


def check_thresholds_out(out, *, force: bool = False, inputs=()) -> Path:
    """Refuse, before any work, a thresholds file (and its ``.json`` report beside it) that would replace a file
    ``nsmo calibrate`` did not write, unless ``force``; or an input of the command; or a place nothing can be
    written."""
    out = check_out_file(out, suffix=".toml", force=force, inputs=inputs, ours=_ours)
    check_out_file(out.with_suffix(".json"), force=force, inputs=inputs, ours=_ours)
    return out


def write_calibration(out: str | Path, robot, cal, logs, report: dict, *, static: bool = False,
                      record: dict | None = None) -> tuple[Path, Path]:
    """Write the ``[protection]`` TOML (static thresholds with ``static``, else the dynamic ones), with ``record`` as
    its ``[calibrated]`` table (:func:`nsmo.detect.provenance.calibration_record`), and the JSON report beside it (same
    name, ``.json``); returns both paths."""
    from ..detect.provenance import check_within_effort

    out = Path(out)
    check_within_effort(cal.tau_s if static else cal.tau_cap, robot, "nsmo calibrate")   # before anything is written
    comment = (f"{SIGNATURE} on {', '.join(str(p) for p in logs)} ({cal.duration:.3g} s), robot {robot.name};\n"
               f"{'static' if static else 'dynamic'} thresholds, quantile {cal.quantile:g}, margin {cal.margin:g}.\n"
               f"Static alternative: tau_s = {np.round(cal.tau_s, 4).tolist()}")
    out.parent.mkdir(parents=True, exist_ok=True)
    doc = {"protection": cal.table(dynamic=not static), **({"calibrated": record} if record else {})}
    atomic_write_text(out, dumps(doc, comment))
    atomic_write_text(out.with_suffix(".json"), json.dumps({"written_by": SIGNATURE, **report}, indent=2))
    return out, out.with_suffix(".json")
