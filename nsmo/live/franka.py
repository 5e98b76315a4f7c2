"""A Franka FR3 (or Panda) through ``pylibfranka``, the official libfranka bindings, as an
:class:`~nsmo.live.interface.Arm` (``franka://HOST``; ``pip install 'nsmo[franka]'``).

* **Torque control.** ``Robot.start_torque_control()``, then per period ``readOnce()`` (the state and the time since
  the last one) and ``writeOnce(Torques)``. The arm compensates its own weight (and that of the load it is told
  about) with its own model: :meth:`FrankaArm.gravity` is libfranka's ``Model.gravity`` at the last state, which the
  loop subtracts from what it sends (and a load the arm was not told about shows in τ̂_d and in the log, where
  ``nsmo identify`` finds it). Where libfranka's model is not the one the arm compensates with — franka-sim's
  ``Model.gravity`` is zero while its physics cancels the weight of the URDF's links — ``gravity_model`` (a
  :class:`nsmo.Robot`; ``nsmo drive --arm-gravity URDF``) names the one it is.
* **Reflexes.** libfranka stops the arm when its own external-torque estimate passes the *upper* collision
  thresholds. :meth:`FrankaArm.begin` sets them (``set_collision_behavior``) to the joints' effort limits, far above
  any threshold nsmo calibrates, so that nsmo's reaction acts first and libfranka's reflex stays the last line.
* **Latency.** ``franka://HOST?latency=N``: the torque of a write acts N periods later than the loop otherwise
  assumes. franka-sim's is 2 (a trajectory's start, where the torque ramps at its rate limit, reads 2.3 N m on joint
  2 with 0 and 0.6-0.75 N m with 2; ``python benchmarks/live_latency.py`` measures it on a recording); measure a real
  arm's the same way.
* **Real time.** A real arm wants ``RealtimeConfig.kEnforce`` on a real-time kernel (``realtime=True``); the default
  here, ``kIgnore``, runs anywhere (franka-sim, a development machine) and lets the loop measure its own lateness.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import ArmError, NsmoError
from .interface import ArmState

__all__ = ["FrankaArm"]

#: The FR3's limits (Franka's datasheet and the URDF it serves): joint torque, torque rate.
FR3_TORQUE_LIMIT = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
FR3_TORQUE_RATE = 1000.0
#: What the observer's default design takes as the FR3's joint reading resolution, rad (its link-side encoders
#: resolve far finer than the 2^16-count default; 2^20 counts per turn).
FR3_RESOLUTION = 2 * np.pi / 2**20
JOINT_NAMES = tuple(f"joint{i}" for i in range(1, 8))


def _latency(query: str, address: str) -> int:
    """``latency=N`` of a ``franka://HOST?latency=N`` address: periods between a write and the torque acting."""
    from urllib.parse import parse_qs

    from ..errors import ConfigError

    opts = {k: v[-1] for k, v in parse_qs(query).items()}
    if set(opts) != {"latency"} or not opts["latency"].isdigit() or int(opts["latency"]) > 10:
        raise ConfigError(address, "option", query, "latency=N, the periods (0 to 10) between a write and the torque "
                                                    "acting (franka-sim: 2, python benchmarks/live_latency.py)")
    return int(opts["latency"])


class FrankaArm:
    """A Franka arm at ``host`` (module docstring). ``joint_names`` are the URDF's (``joint1`` ... ``joint7``, as the FR3
    URDF franka-sim serves names them); a model whose names differ is refused by the loop."""

    def __init__(self, host: str, *, realtime: bool = False, joint_names=JOINT_NAMES, gravity_model=None,
                 latency: int = 0):
        self.host, _, query = host.partition("?")
        self.address = f"franka://{host}"
        self.latency = _latency(query, self.address) if query else int(latency)
        self.joint_names = tuple(joint_names)
        self.dt = 1e-3
        self.compensates_gravity = True
        self.torque_limit = FR3_TORQUE_LIMIT.copy()
        self.torque_rate_limit = FR3_TORQUE_RATE
        self.encoder_resolution = FR3_RESOLUTION
        self.realtime = realtime
        self.gravity_model = gravity_model
        self._robot = self._control = self._model = self._raw = self._q = None
        self._gravity = None if gravity_model is None else (gravity_model.model, gravity_model.model.createData())
        self._pf = None

    def _fail(self, what: str, exc: Exception) -> ArmError:
        return ArmError(self.address, f"{what}: {exc}")

    def _state(self, st) -> ArmState:
        self._raw, self._q = st, np.array(st.q)
        return ArmState(st.time.to_sec(), self._q, np.array(st.tau_J_d), dq=np.array(st.dq),
                        tau_J=np.array(st.tau_J), success_rate=float(st.control_command_success_rate))

    def connect(self) -> ArmState:
        try:
            import pylibfranka as pf
        except ImportError:
            raise NsmoError(f"{self.address}: pylibfranka is not installed (pip install 'nsmo[franka]')") from None
        self._pf = pf
        config = pf.RealtimeConfig.kEnforce if self.realtime else pf.RealtimeConfig.kIgnore
        try:
            self._robot = pf.Robot(self.host, config)
            self._model = self._robot.load_model()
            return self._state(self._robot.read_once())
        except Exception as exc:               # libfranka's NetworkException, IncompatibleVersionException, ...
            raise self._fail("cannot connect", exc) from None

    def begin(self) -> ArmState:
        limits = self.torque_limit.tolist()
        try:
            self._robot.set_collision_behavior(limits, limits, [100.0] * 6, [100.0] * 6)
            self._control = self._robot.start_torque_control()
            st, _ = self._control.readOnce()
        except Exception as exc:
            raise self._fail("cannot start torque control", exc) from None
        return self._state(st)

    def read(self) -> ArmState:
        try:
            st, _ = self._control.readOnce()
        except Exception as exc:               # a reflex, a lost connection: libfranka has stopped the arm
            raise self._fail("the control session ended", exc) from None
        return self._state(st)

    def gravity(self) -> np.ndarray:
        """The gravity torque the arm adds to every command, at the last state: libfranka's ``Model.gravity``, or
        ``gravity_model``'s G(q) where one was given."""
        if self._gravity is not None:
            return pin.computeGeneralizedGravity(*self._gravity, self._q)
        return np.array(self._model.gravity(self._raw))

    def write(self, tau) -> None:
        try:
            self._control.writeOnce(self._pf.Torques(np.asarray(tau, dtype=float).tolist()))
        except Exception as exc:
            raise self._fail("the command was refused", exc) from None

    def stop(self) -> None:
        """End the session with ``motion_finished`` (the arm holds its pose), then ``Robot.stop()``, and close the
        connection (libfranka's robot serves one client: a connection kept open would make the next
        :meth:`connect`, of this arm or another in the process, wait for ever); errors here are swallowed: the arm
        stops itself when its session ends anyway."""
        control, self._control = self._control, None
        if control is not None:
            try:
                last = self._pf.Torques([0.0] * 7)
                last.motion_finished = True
                control.writeOnce(last)
            except Exception:                  # noqa: BLE001 — stopping must not raise
                pass
        robot, self._robot, self._model = self._robot, None, None
        if robot is not None:
            try:
                robot.stop()
            except Exception:                  # noqa: BLE001
                pass
            del robot                          # the last reference: pylibfranka closes the connection
