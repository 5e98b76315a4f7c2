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

__version__ = "0.2.0"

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
