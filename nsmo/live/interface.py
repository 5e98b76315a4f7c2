"""What the live loop needs from an arm: connect, read a state, write a torque, stop.

An arm is anything with the methods and attributes of :class:`Arm`. nsmo ships two: :class:`~nsmo.live.simulated.
SimulatedArm` (nsmo's own simulated plant, no extra dependency) and :class:`~nsmo.live.franka.FrankaArm` (a Franka
FR3 or Panda through ``pylibfranka``). Another arm needs the same five calls: docs/live.md says what each must do.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np

__all__ = ["Arm", "ArmState"]


class ArmState(NamedTuple):
    """One state of the arm, as its interface reports it.

    Attributes:
        t: The robot's own clock, s (a real arm's: a period the client missed shows as a jump of 2 periods or more).
        q: Joint positions (n,).
        tau: The torque the arm was told to apply over the last period (n,), in the model's sense: above gravity for
            an arm that compensates its own weight.
        dq: Measured joint velocities (n,), if the arm reports them.
        tau_J: Measured joint torques (n,), if the arm reports them.
        success_rate: The arm's share of commands that arrived in time (libfranka's
            ``control_command_success_rate``), if it reports one.
    """

    t: float
    q: np.ndarray
    tau: np.ndarray
    dq: np.ndarray | None = None
    tau_J: np.ndarray | None = None
    success_rate: float | None = None


class Arm(Protocol):
    """The interface of an arm the live loop drives (:func:`nsmo.live.drive`).

    Attributes:
        address: How it was reached (``franka://HOST``, ``sim://SCENARIO``), for messages and records.
        joint_names: Its joints, in its order (must be the model's).
        dt: Its nominal control period, s.
        compensates_gravity: Whether it adds a gravity torque of its own to what it is sent (a Franka arm in torque
            control, from its own model and the load it was told about): the loop then sends u − :meth:`gravity`.
        torque_limit: Largest |torque| it accepts per joint (n,), N m.
        torque_rate_limit: Largest |dτ/dt| it accepts, N m/s (``inf``: none).
        encoder_resolution: The resolution of its joint readings, rad (what the observer's default design uses).
        latency: Periods between a write and the torque acting on the joints, beyond the one the loop assumes (the
            torque of a write acts over the next period): the observer is told a torque acted that many periods
            later, and the log records it there. 0 for nsmo's simulated arm; measure it for a real one
            (``python benchmarks/live_latency.py``).
    """

    address: str
    joint_names: tuple
    dt: float
    compensates_gravity: bool
    torque_limit: np.ndarray
    torque_rate_limit: float
    encoder_resolution: float
    latency: int

    def connect(self) -> ArmState:
        """Reach the arm and read its state, without moving it."""

    def begin(self) -> ArmState:
        """Start torque control; returns the first state of the control session."""

    def read(self) -> ArmState:
        """The next state (blocks until it arrives)."""

    def gravity(self) -> np.ndarray:
        """The gravity torque the arm adds to what it is sent, at its last state (n,); zeros if it adds none. The
        array may be the arm's own buffer, valid until the next call (the loop copies it)."""

    def write(self, tau: np.ndarray) -> None:
        """The torque to apply from now until the next write (n,)."""

    def stop(self) -> None:
        """End torque control: the arm holds its pose (or brakes). Safe to call more than once, and after an error."""
