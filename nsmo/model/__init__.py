"""The robot model: a URDF (+ TOML sidecar) loaded into Pinocchio, and the catalog of known robots.

* :mod:`~nsmo.model.robot` — :class:`Robot`, the dynamics of eq. (1);
* :mod:`~nsmo.model.urdf` — reading and normalizing a URDF;
* :mod:`~nsmo.model.sidecar` — the TOML sidecar keys (armature, friction, ...);
* :mod:`~nsmo.model.catalog` — :func:`load_robot` by name, :func:`available_robots`.
"""

from .catalog import available_robots, load_robot
from .robot import Robot
from .sidecar import SIDECAR_KEYS

__all__ = ["Robot", "SIDECAR_KEYS", "available_robots", "load_robot"]
