"""The arm itself: a robot's interface, and the protected 1 kHz loop on it (``nsmo drive``).

After the simulation in the pipeline: the loop runs :class:`nsmo.ControlCycle` on a real arm's interface, or on
nsmo's own simulated arm behind the same calls.

* :mod:`~nsmo.live.interface` — :class:`Arm` (connect, begin, read, write, stop) and :class:`ArmState`;
* :mod:`~nsmo.live.simulated` — :class:`SimulatedArm` (``sim://SCENARIO``);
* :mod:`~nsmo.live.franka` — :class:`FrankaArm` (``franka://HOST``, through ``pylibfranka``);
* :mod:`~nsmo.live.loop` — :func:`drive`, :class:`Target`, :class:`DriveLog`;
* ``franka_sim_server.py`` — a franka-sim FR3 that differs from its URDF, with scripted pushes and obstacles and
  their ground truth (run in franka-sim's own environment; it imports nothing of nsmo).
"""

from ..errors import ConfigError
from .franka import FrankaArm
from .interface import Arm, ArmState
from .loop import DriveLog, Target, drive
from .simulated import SimulatedArm

__all__ = ["Arm", "ArmState", "DriveLog", "FrankaArm", "SimulatedArm", "Target", "drive", "open_arm"]


def open_arm(address: str, *, gravity_model=None):
    """The arm at ``address``: ``franka://HOST`` (:class:`FrankaArm`; ``gravity_model``: the model it compensates its
    weight with, if not libfranka's own) or ``sim://SCENARIO[?options]`` (:class:`SimulatedArm`). Nothing is
    connected yet (:meth:`Arm.connect` does)."""
    scheme, sep, rest = str(address).partition("://")
    if not sep or not rest or scheme not in ("franka", "sim"):
        raise ConfigError("argument", "address", address, "franka://HOST or sim://SCENARIO")
    if scheme == "franka":
        return FrankaArm(rest, gravity_model=gravity_model)
    return SimulatedArm.from_address(rest)
