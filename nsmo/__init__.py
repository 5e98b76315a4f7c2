"""nsmo: sensorless protective control of robot manipulators.

A sliding mode observer on a descriptor-form model estimates joint velocities
and disturbance torques from joint encoders alone; a sliding mode controller
tracks a trajectory; a protective layer bounds the torque or bends the
trajectory when the disturbance is strong. Dynamics come from Pinocchio, for
any fixed-base manipulator described by a URDF.

Reference: "Protective Control for Robot Manipulator by Sliding Mode Based
Disturbance Reconstruction Approach" (equation numbers in docstrings refer to it).
"""

from ._cache import set_numba_cache_dir
from .errors import (
    CalibrationError,
    ConfigError,
    DesignError,
    IdentificationError,
    InputError,
    LogError,
    MissingMeshWarning,
    NsmoError,
    UnknownNameError,
    UrdfError,
)

set_numba_cache_dir()

__version__ = "0.3.0"

__all__ = [
    "CalibrationError",
    "ConfigError",
    "ControlCycle",
    "ControllerGains",
    "DesignError",
    "DisturbanceKalmanFilter",
    "Estimate",
    "ObserverGains",
    "ProtectionParams",
    "SlidingModeController",
    "SlidingModeObserver",
    "IdentificationError",
    "InputError",
    "LogError",
    "MissingMeshWarning",
    "MomentumObserver",
    "NsmoError",
    "Robot",
    "UnknownNameError",
    "UrdfError",
    "available_robots",
    "design_controller",
    "design_observer",
    "load_robot",
]

#: The pipeline's stages and the names above, imported when first used (``nsmo.io.prepare_log(...)`` after ``import
#: nsmo`` alone; ``nsmo.ControlCycle`` loads the control stage), so that ``import nsmo`` and ``nsmo --version`` load
#: neither Pinocchio nor numba (PEP 562).
_STAGES = ("model", "design", "estimation", "detect", "control", "sim", "live", "report", "sweep", "io", "identify")
_NAMES = {"ControlCycle": "control", "SlidingModeController": "control", "ControllerGains": "design",
          "ObserverGains": "design", "design_controller": "design", "design_observer": "design",
          "ProtectionParams": "detect", "Estimate": "estimation", "MomentumObserver": "estimation",
          "DisturbanceKalmanFilter": "estimation",
          "SlidingModeObserver": "estimation", "Robot": "model", "available_robots": "model", "load_robot": "model"}


def __getattr__(name):
    import importlib

    if name in _STAGES:
        return importlib.import_module(f"nsmo.{name}")
    if name in _NAMES:
        value = getattr(importlib.import_module(f"nsmo.{_NAMES[name]}"), name)
        globals()[name] = value                      # once: later lookups are plain attribute reads
        return value
    raise AttributeError(f"module 'nsmo' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_STAGES))
