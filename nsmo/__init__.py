"""nsmo: sensorless protective control of robot manipulators.

A sliding mode observer on a descriptor-form model estimates joint velocities
and disturbance torques from joint encoders alone; a sliding mode controller
tracks a trajectory; a protective layer bounds the torque or bends the
trajectory when the disturbance is strong. Dynamics come from Pinocchio, for
any fixed-base manipulator described by a URDF.

Reference: "Protective Control for Robot Manipulator by Sliding Mode Based
Disturbance Reconstruction Approach" (equation numbers in docstrings refer to it).
"""

from .control import ControlCycle, SlidingModeController
from .design import ControllerGains, ObserverGains, design_controller, design_observer
from .detect import ProtectionParams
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
from .estimation import Estimate, MomentumObserver, SlidingModeObserver
from .model import Robot, available_robots, load_robot

__version__ = "0.3.0"

__all__ = [
    "CalibrationError",
    "ConfigError",
    "ControlCycle",
    "ControllerGains",
    "DesignError",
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

#: The pipeline's stages, imported when first used (``nsmo.io.prepare_log(...)`` after ``import nsmo`` alone), so that
#: ``import nsmo`` (and ``nsmo --version``) does not load what a script never touches.
_STAGES = ("model", "design", "estimation", "detect", "control", "sim", "live", "report", "io", "identify")


def __getattr__(name):
    if name in _STAGES:
        import importlib

        return importlib.import_module(f"nsmo.{name}")
    raise AttributeError(f"module 'nsmo' has no attribute {name!r}")
