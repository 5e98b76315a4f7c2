"""What a thresholds file was calibrated for: the robot, its joints and the observer — recorded, and checked on use.

Thresholds hold only for the observer they were calibrated with: τ̂_d's noise and lag grow with the bandwidth, and
the bandwidth follows the encoder resolution and the rate (:func:`nsmo.design_observer`). Calibrated with 2¹⁶
counts (ω = 110 rad/s) and used with 2²⁰ (ω = 333 rad/s), thresholds flag seconds of contact-free motion. So
``nsmo calibrate`` writes a ``[calibrated]`` table beside ``[protection]``:

.. code-block:: toml

    [calibrated]
    robot = "ur5"                       # the model's name
    joints = ["shoulder_pan_joint", ...]
    model_sha256 = "..."                # of the model's URDF (and sidecar), where it has a file
    rate_hz = 1000.0
    bandwidth_rad_s = 110.2
    encoder_counts = 65536.0

:func:`check_thresholds` is called wherever a thresholds file meets a robot and an observer (``nsmo run
--thresholds``, ``nsmo estimate --thresholds``, ``nsmo drive --thresholds``), and :class:`nsmo.ControlCycle`
checks the record :meth:`~nsmo.ProtectionParams.from_toml` keeps (``ProtectionParams.calibrated``): other joints
are an error (the file is another robot's); another rate, bandwidth, encoder resolution or model is a warning
naming both values. A file without the record (written by hand, or by nsmo before 0.3) is not checked. Thresholds
at or above a joint's effort limit warn where a file is read (:func:`check_within_effort`). ``nsmo estimate`` and
``nsmo drive`` given ``--thresholds`` and neither ``--bandwidth`` nor ``--counts`` design the observer of the
record (its bandwidth and encoder counts): on an FR3, whose encoders would otherwise give 333 rad/s, thresholds
calibrated at 110 rad/s flagged a contact-free 10 s motion 26 times, and twice (both in its first 0.2 s) with the
record's observer.
"""

from __future__ import annotations

import hashlib
import warnings
from pathlib import Path

import numpy as np

from ..errors import ConfigError

__all__ = ["calibration_record", "check_record", "check_thresholds", "check_within_effort", "model_digest"]


def model_digest(robot) -> str | None:
    """SHA-256 of the model's URDF file and of its sidecar (where it has one), or ``None`` for a model with no file."""
    if robot.source is None or not Path(robot.source).is_file():
        return None
    h = hashlib.sha256(Path(robot.source).read_bytes())
    side = Path(robot.source).with_suffix(".toml")
    if side.is_file():
        h.update(side.read_bytes())
    return h.hexdigest()


def calibration_record(robot, dt: float, gains, encoder_resolution: float | None) -> dict:
    """The ``[calibrated]`` table of thresholds fitted with ``robot``'s model, at period ``dt``, by ``gains``."""
    rec = {"robot": robot.name, "joints": list(robot.joint_names), "rate_hz": 1.0 / dt}
    digest = model_digest(robot)
    if digest is not None:
        rec["model_sha256"] = digest
    if np.isfinite(getattr(gains, "bandwidth", np.nan)):
        rec["bandwidth_rad_s"] = float(gains.bandwidth)
    if encoder_resolution is not None:
        rec["encoder_counts"] = float(2 * np.pi / encoder_resolution)
    return rec


def _differs(a: float, b: float) -> bool:
    return abs(a - b) > 1e-3 * max(abs(a), abs(b))


def check_record(rec, source, robot, *, dt: float | None = None, gains=None,
                 encoder_resolution: float | None = None) -> None:
    """Check a ``[calibrated]`` record (``rec``, read from ``source``) against the robot and the observer it is used
    with; ``None`` for what is not known where it is used. :func:`check_thresholds` and
    :class:`nsmo.ControlCycle` call it.

    Raises:
        ConfigError: The record's joints are not the robot's.
    Warns:
        UserWarning: Another rate, bandwidth, encoder resolution or model than the calibration's, with both values.
    """
    if not isinstance(rec, dict):
        return
    if list(rec.get("joints", [])) != list(robot.joint_names):
        raise ConfigError(str(source), "calibrated.joints", rec.get("joints"),
                          f"the joints of '{robot.name}', {list(robot.joint_names)} (thresholds of another robot)")
    now = {"rate_hz": None if dt is None else 1.0 / dt,
           "bandwidth_rad_s": getattr(gains, "bandwidth", None) if gains is not None else None,
           "encoder_counts": None if encoder_resolution is None else 2 * np.pi / encoder_resolution}
    for key, value in now.items():
        if value is not None and key in rec and np.isfinite(value) and _differs(float(rec[key]), float(value)):
            warnings.warn(f"{source}: calibrated at {key} = {float(rec[key]):.6g}, used at {value:.6g}: thresholds "
                          "hold for the observer they were calibrated with (calibrate again, or give the same "
                          "--counts/--bandwidth/rate)", stacklevel=1)   # here: one warning per process, per text
    digest = model_digest(robot)
    if digest is not None and rec.get("model_sha256") not in (None, digest):
        warnings.warn(f"{source}: calibrated with another model file than {robot.source}", stacklevel=1)


def check_thresholds(path, robot, *, dt: float | None = None, gains=None, encoder_resolution: float | None = None):
    """Check a thresholds file's ``[calibrated]`` record against where it is used (module docstring and
    :func:`check_record`)."""
    from .._toml import load_toml

    doc = load_toml(Path(path))
    check_record(doc.get("calibrated"), path, robot, dt=dt, gains=gains, encoder_resolution=encoder_resolution)
    check_within_effort(doc.get("protection", {}).get("tau_s"), robot, str(path), refuse=False)


def check_within_effort(tau_s, robot, source: str, *, refuse: bool = True) -> None:
    """Refuse (or with ``refuse=False`` warn about) thresholds at or above a joint's effort limit: no contact could
    raise the flag there (thresholds in other units, or calibrated on a log in degrees or holding contacts). Read
    from a file it warns, since a threshold set that high on purpose turns detection off on that joint."""
    if tau_s is None:
        return
    try:
        tau_s = np.broadcast_to(np.asarray(tau_s, dtype=float), (robot.n,))
    except (TypeError, ValueError):
        return                                   # the protection table's own check names a malformed value
    over = [(name, float(x), float(lim)) for name, x, lim in zip(robot.joint_names, tau_s, robot.tau_max)
            if np.isfinite(lim) and x >= lim]
    if over:
        name, x, lim = over[0]
        what = (f"joint {name}'s {x:.4g} N m is at or above its limit {lim:.4g} N m, where no contact could raise the "
                "flag (a log in other units, or one that held contacts?)")
        if refuse:
            raise ConfigError(source, "protection.tau_s", [round(float(v), 6) for v in tau_s],
                              f"thresholds below the effort limits: {what}")
        warnings.warn(f"{source}: thresholds tau_s: {what}", stacklevel=1)
