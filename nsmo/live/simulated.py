"""An arm on nsmo's own simulation: a scenario's plant and events behind the :class:`~nsmo.live.interface.Arm` calls.

``sim://SCENARIO`` drives the simulated arm of a scenario (a bundled name or a file): its ``[plant]`` (an arm that
differs from the model), its events (ropes, balls, torques) and friction, its encoders; the scenario's reference,
gains and protection are *not* used — the live loop brings its own. So everything the loop does on a real arm can
be tried, tested and measured here with nothing more installed. Options after ``?``:

* ``gravity=compensated`` — the arm adds the gravity torque of its *model* (the scenario's robot, not its
  ``[plant]``) to what it is sent, as a Franka arm adds its own model's;
* ``miss_every=N`` — every N-th period the state comes one period late (the command is held over two periods), as
  when a real loop misses its deadline;
* ``noise=SIGMA`` — Gaussian encoder noise, rad (seeded);
* ``realtime=1`` — states come at the wall clock's pace, as from a real arm (default: as fast as the loop runs);
* ``delay=N`` — a write acts N periods later (a real interface's command latency; franka-sim's is 2), and
  ``latency=N`` — what the loop is told it is (:attr:`~nsmo.live.interface.Arm.latency`).
"""

from __future__ import annotations

import collections
import copy
import time
from urllib.parse import parse_qs

import numpy as np
import pinocchio as pin

from ..errors import ConfigError
from ..sim import load_scenario
from ..sim.environment import Environment, PlantFriction
from ..sim.plant import Plant, quantize
from .interface import ArmState

__all__ = ["SimulatedArm"]


class SimulatedArm:
    """The simulated arm of a scenario (module docstring), as an :class:`~nsmo.live.interface.Arm`.

    Args:
        scenario: A :class:`nsmo.sim.Scenario` (its plant, events, friction, encoders, q0 and period).
        compensates_gravity: The arm adds G(q) of the scenario's model to the torque it is sent.
        miss_every: Every this many periods, one state is skipped (0: none).
        noise: Encoder noise, rad (standard deviation).
        realtime: Pace the states to the wall clock.
        address: How it is named in records.
        delay: Periods a write waits before the plant applies it (a real interface's command latency; franka-sim's
            is 2); ``latency``: what the loop is told it is (:attr:`~nsmo.live.interface.Arm.latency`).

    Attributes:
        truth: Per state read, the events' joint torque acting then (a list of (t, τ_env) pairs): what the loop's
            τ̂_d should find.
    """

    def __init__(self, scenario, *, compensates_gravity: bool = False, miss_every: int = 0, noise: float = 0.0,
                 realtime: bool = False, address: str | None = None, delay: int = 0, latency: int = 0):
        sc = scenario
        self.scenario = sc
        self.address = address or f"sim://{sc.name}"
        self.plant_robot = sc.true_robot
        self.joint_names = tuple(sc.robot.joint_names)
        self.dt = sc.dt
        self.compensates_gravity = bool(compensates_gravity)
        self.torque_limit = np.where(np.isfinite(sc.true_robot.tau_max), sc.true_robot.tau_max, 1e4)
        self.torque_rate_limit = np.inf
        self.latency = int(latency)                         # what the loop is told (Arm.latency)
        self.delay = int(delay)                             # what the plant does: a write acts this much later
        self.miss_every, self.noise, self.realtime = int(miss_every), float(noise), bool(realtime)
        self._wall0 = 0.0
        self._counts = sc.encoder_counts
        self.encoder_resolution = 2 * np.pi / sc.encoder_counts if sc.encoder_counts else 2 * np.pi / 2**20
        self._rng = np.random.default_rng(0)
        self._plant = self._env = None
        self._u = np.zeros(len(self.joint_names))
        self._queue: collections.deque = collections.deque()
        self._reads = 0
        self.truth: list = []
        model = sc.robot.model                              # G(q) of the model, the arm's own data (gravity())
        self._gravity = (model, model.createData()) if self.compensates_gravity else None
        self._no_gravity = np.zeros(len(self.joint_names))
        self._gravity_t = None                              # the plant's time of the last G(q) (one call per period)

    @classmethod
    def from_address(cls, rest: str) -> "SimulatedArm":
        """``SCENARIO[?key=value&...]`` of a ``sim://`` address (module docstring)."""
        name, _, query = rest.partition("?")
        opts = {k: v[-1] for k, v in parse_qs(query, strict_parsing=False).items()} if query else {}
        unknown = set(opts) - {"gravity", "miss_every", "noise", "realtime", "delay", "latency"}
        lags = [opts.get(k, "0") for k in ("delay", "latency")]
        if unknown or opts.get("gravity", "compensated") not in ("compensated", "model") \
                or opts.get("realtime", "0") not in ("0", "1") or not all(x.isdigit() and int(x) <= 10 for x in lags):
            raise ConfigError(f"sim://{rest}", "option", sorted(unknown) or query,
                              "gravity=compensated|model, miss_every=N, noise=SIGMA, realtime=0|1, delay=N and "
                              "latency=N (periods, 0 to 10)")
        try:
            miss, noise = int(opts.get("miss_every", 0)), float(opts.get("noise", 0.0))
        except ValueError:
            raise ConfigError(f"sim://{rest}", "miss_every/noise", query, "an integer and a number") from None
        if miss < 0 or miss == 1 or not np.isfinite(noise) or noise < 0:
            raise ConfigError(f"sim://{rest}", "miss_every/noise", query,
                              "miss_every 0 (none) or at least 2, and a non-negative noise")
        return cls(load_scenario(name), compensates_gravity=opts.get("gravity") == "compensated", miss_every=miss,
                   noise=noise, realtime=opts.get("realtime") == "1", address=f"sim://{rest}",
                   delay=int(lags[0]), latency=int(lags[1]))

    def _state(self) -> ArmState:
        p = self._plant
        y = quantize(p.q, self._counts)
        if self.noise > 0:
            y = y + self._rng.normal(0.0, self.noise, y.shape)
        return ArmState(p.t, y, self._u.copy(), dq=p.v.copy())

    def connect(self) -> ArmState:
        sc = self.scenario
        self._plant = Plant(self.plant_robot, self.dt, substeps=sc.substeps, q0=sc.q0)
        events = [copy.deepcopy(e) for e in sc.events]          # bound and changed by the run: copies
        self._env = Environment(self.plant_robot, events, PlantFriction(**sc.friction) if sc.friction else None)
        self._u[:] = 0.0
        self._gravity_t = None
        self._queue = collections.deque(np.zeros(len(self.joint_names)) for _ in range(self.delay))
        return self._state()

    def begin(self) -> ArmState:
        self._reads = 0
        self._wall0 = time.perf_counter() - self._plant.t
        self.truth = []
        return self._state()

    def write(self, tau) -> None:
        self._queue.append(np.clip(np.asarray(tau, dtype=float), -self.torque_limit, self.torque_limit))
        self._u = self._queue.popleft()                   # the write of `delay` periods ago acts now

    def read(self) -> ArmState:
        p, env = self._plant, self._env
        self._reads += 1
        periods = 2 if self.miss_every and self._reads % self.miss_every == 0 else 1
        for _ in range(periods):
            env.discrete_update(p.t, self.dt, p.q, p.v)
            p.step(self._u + self.gravity(), env)
            self.truth.append((p.t, p.event_torque.copy()))
        if self.realtime:
            wait = self._wall0 + p.t - time.perf_counter()
            if wait > 0:
                time.sleep(wait)
        return self._state()

    def gravity(self) -> np.ndarray:
        """G(q) at the plant's pose, computed once per pose: the loop asks for it, then the plant's step applies it."""
        if self._gravity is None:
            return self._no_gravity
        if self._gravity_t != self._plant.t:
            pin.computeGeneralizedGravity(*self._gravity, self._plant.q)
            self._gravity_t = self._plant.t
        return self._gravity[1].g

    def stop(self) -> None:
        self._u = np.zeros(len(self.joint_names))
