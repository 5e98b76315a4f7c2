"""A franka-sim FR3 that differs from its URDF, with scripted pushes and obstacles, and its ground truth on file.

Run in franka-sim's own environment (it pins NumPy 1.26 and MuJoCo < 3.3; this file imports nothing of nsmo)::

    FRANKA_VENV/bin/python franka_sim_server.py --port 1337 --config scene.json --truth truth.jsonl

It builds an MJCF from the FR3 URDF that franka-sim serves (its mesh references stripped: MuJoCo compiles the
inertias, and ``mujoco.MjSpec`` writes the MJCF), changes what the config asks of it (joint friction, armature,
damping, a payload on the flange), gives every link a capsule for contacts and adds the obstacles, then serves it
through franka-sim's ``FrankaSimServer`` on the libfranka wire protocol (torque control; the arm compensates its own
weight, as the real FR3 does, by MuJoCo's per-body gravcomp).

The config (JSON), every key optional::

    {"joints": {"frictionloss": [7], "damping": [7], "armature": [7] (default 0.1 each)},
     "payload": {"mass": kg, "com": [x, y, z] in the flange frame, "compensated": false},
     "pushes": [{"body": "link5", "start": s, "duration": s, "force": [fx, fy, fz] N in world axes}],
     "obstacles": [{"name": "wall", "pos": [x, y, z], "size": [hx, hy, hz]}],
     "force_limit": N (default 140: each contact episode's time above it)}

**The robot's clock is the physics' clock.** franka-sim numbers its states by the count it has sent, and runs its
physics and its state stream on two threads, each paced to the wall clock: when one falls behind the other (two
cores, three threads, one interpreter lock), a state carries the same positions as the one before under a new
number, or the physics runs on while the counter does not. Either way the robot's time (``RobotState.time``, from
the message id) is not the time the positions were taken at, and a derivative of them sees kicks that never
happened. A real FR3 samples its joints every millisecond and numbers the state by that millisecond. This launcher
does the same (:meth:`ScriptedSim.get_robot_state`): the state stream takes each new physics snapshot once, waits
for the next if there is none yet, and stamps the state with the physics step it was taken at, so a period the
client misses shows as a jump of the message id, as on the arm.

The URDF has no rotor inertia, and joint 7's link inertia is tiny (1e-4 kg m^2 seen at the joint): without armature
franka-sim's idle position servo cannot hold that joint at a 1 ms step. Unless the config says otherwise every joint
gets the armature of MuJoCo Menagerie's Franka models, 0.1 kg m^2.

Times of pushes count from the first torque command of the session (the client's start of control). The truth file
A payload the arm was not told about (``"compensated": false``, the default) keeps its weight: the arm compensates
its own links' (the URDF's masses), as a real FR3 compensates its model and the load it was configured with.

The truth file gets one JSON object per line, flushed as it happens: ``{"kind": "start", ...}`` when torque control starts, each
push's onset and end (the physics ``step`` then — the robot's clock, in ms, as the states are numbered —, the time since the start, the joint torque J^T F it
makes), and each obstacle contact's onset, and at its end its peak normal force, the time above ``force_limit`` and
the impulse (``"open"``, with the figures so far, for one still going when the server stops).
"""

from __future__ import annotations

import argparse
import inspect
import json
import logging
import re
import signal
import sys
import tempfile
import threading
from pathlib import Path

import mujoco
import numpy as np

from franka_sim.control_modes import ControlMode
from franka_sim.franka_sim_server import FrankaSimServer
from franka_sim.mujoco_franka_sim import MujocoFrankaSim

FLANGE = 0.107          # link7 → flange (the URDF's joint8)
CONTACT_ON = 0.5        # N: a contact episode starts above this normal force
FORCE_LIMIT = 140.0     # N: ISO/TS 15066's quasi-static limit for the hand; each episode's time above it is kept
DEFAULT_ARMATURE = 0.1  # kg m^2, MuJoCo Menagerie's Franka joints (module docstring)


def _child_offset(body) -> np.ndarray:
    """Where the body's child joint sits in its frame (the flange for link7)."""
    kids = [b for b in body.bodies if b.name != "payload"]
    return np.array(kids[0].pos) if kids else np.array([0.0, 0.0, FLANGE])


def build_mjcf(config: dict, out: Path) -> Path:
    """The FR3 MJCF of the module docstring, written to ``out``."""
    urdf_text = (Path(FrankaSimServer.DEFAULT_ARM_URDF)).read_text()
    urdf_text = re.sub(r"<visual\b.*?</visual>", "", urdf_text, flags=re.S)
    urdf_text = re.sub(r"<collision\b.*?</collision>", "", urdf_text, flags=re.S)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fr3.urdf"
        path.write_text(urdf_text)
        spec = mujoco.MjSpec.from_file(str(path))
    joints = {"armature": [DEFAULT_ARMATURE] * 7, **config.get("joints", {})}
    arm = [j for j in spec.joints if re.fullmatch(r"joint[1-7]", j.name)]
    for key in ("frictionloss", "damping", "armature"):
        if key in joints:
            for j, value in zip(arm, joints[key]):
                setattr(j, key, float(value))
    for body in spec.bodies:
        if re.fullmatch(r"link[1-7]", body.name):
            geom = body.add_geom()
            geom.name = f"{body.name}_capsule"
            geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
            end = _child_offset(body)
            geom.fromto = [0.0, 0.0, 0.0, *end] if np.linalg.norm(end) > 1e-3 else [0, 0, -0.05, 0, 0, 0.05]
            geom.size = [0.055, 0, 0]
            geom.contype, geom.conaffinity = 1, 2      # the links touch obstacles, not each other
            geom.rgba = [0.9, 0.9, 0.9, 0.3]
    payload = config.get("payload")
    if payload:
        link7 = next(b for b in spec.bodies if b.name == "link7")
        load = link7.add_body()
        load.name = "payload"
        load.pos = [0.0, 0.0, FLANGE]
        load.ipos = list(payload.get("com", [0.0, 0.0, 0.05]))
        load.mass = float(payload["mass"])
        r = 0.04
        load.inertia = [0.4 * load.mass * r * r] * 3
        load.explicitinertial = True
    for ob in config.get("obstacles", []):
        geom = spec.worldbody.add_geom()
        geom.name = ob.get("name", "obstacle")
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.pos, geom.size = list(ob["pos"]), list(ob["size"])
        geom.contype, geom.conaffinity = 2, 1
        geom.rgba = [0.8, 0.3, 0.2, 0.6]
    # MuJoCo's URDF import fuses bodies without a joint into their parent: the payload would become part of link7,
    # and the gravcomp that is to leave the payload's weight alone would find no "payload" body
    spec.compiler.fusestatic = False
    spec.compile()
    out.write_text(spec.to_xml())
    return out


class ScriptedSim(MujocoFrankaSim):
    """franka-sim's MuJoCo FR3 with the config's pushes applied and its contacts watched (module docstring)."""

    def __init__(self, model_path: Path, config: dict, truth):
        super().__init__(enable_vis=False, model_path=str(model_path))
        self.config, self.truth = config, truth
        self.server = None
        self.t0 = None
        self.steps = 0
        self._active = set()
        self._contact = {}
        self._snapshot = threading.Condition()
        self._published = self._served = 0          # physics steps: of the last snapshot, of the last one streamed

    def initialize_simulation(self) -> None:
        """franka-sim's model, then the payload's weight left uncompensated unless the config says otherwise
        (franka-sim compensates every body; ``body_gravcomp`` can change after compiling once some body has it)."""
        super().initialize_simulation()
        payload = self.config.get("payload")
        if payload and not payload.get("compensated", False):
            body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "payload")
            if body < 0:                # -1 would index the last body: link7's own weight left uncompensated
                raise RuntimeError(f"{self.model_path}: no body 'payload' in the compiled model")
            self.model.body_gravcomp[body] = 0.0

    def _read_and_publish_state(self) -> None:
        with self._snapshot:
            super()._read_and_publish_state()
            self._published = self.steps
            self._snapshot.notify_all()

    def get_robot_state(self):
        """The latest physics snapshot. To the state stream (module docstring): each snapshot once, stamped with the
        physics step it was taken at (the robot's clock), waiting up to 50 ms for a new one; to franka-sim's other
        readers, at once."""
        caller = inspect.currentframe().f_back.f_code.co_name
        if caller != "start_robot_state_transmission" or self.server is None:
            return super().get_robot_state()
        with self._snapshot:
            self._snapshot.wait_for(lambda: self._published > self._served, timeout=0.05)
            snapshot, step = super().get_robot_state(), self._published
        if step > self._served:
            self._served = step
            self.server.robot_state.state["message_id"] = step
        return snapshot

    def _log(self, **row) -> None:
        """One truth row, stamped with the physics step (the robot's clock in ms: the state stream numbers each state
        by the step it was taken at) and, for information, the state stream's current message id."""
        row["step"] = self.steps
        row["message_id"] = int(self.server.robot_state.state["message_id"]) if self.server is not None else None
        self.truth.write(json.dumps(row) + "\n")
        self.truth.flush()

    def _joint_torque(self, body_id: int, force) -> list:
        jacp = np.zeros((3, self.model.nv))
        mujoco.mj_jacBodyCom(self.model, self.data, jacp, None, body_id)
        return (jacp[:, self.arm_dofs_idx].T @ np.asarray(force, dtype=float)).tolist()

    def _apply_control(self) -> None:
        super()._apply_control()
        self.steps += 1                                   # once per physics step (franka-sim calls it before mj_step)
        if self.t0 is None:
            if self.control_mode != ControlMode.TORQUE:
                return
            self.t0 = float(self.data.time)
            self._log(kind="start", sim_time=self.t0)
        t = float(self.data.time) - self.t0
        self.data.xfrc_applied[:] = 0.0
        for i, push in enumerate(self.config.get("pushes", [])):
            body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, push["body"])
            on = push["start"] <= t < push["start"] + push["duration"]
            if on:
                self.data.xfrc_applied[body, :3] = push["force"]
            if on and i not in self._active:
                self._active.add(i)
                self._log(kind="push", event="onset", index=i, body=push["body"], t=t, force=push["force"],
                          tau=self._joint_torque(body, push["force"]))
            elif not on and i in self._active:
                self._active.discard(i)
                self._log(kind="push", event="end", index=i, body=push["body"], t=t)
        self._watch_contacts(t)

    def _watch_contacts(self, t: float) -> None:
        """Normal force between each obstacle and the arm; an episode's onset, peak and end go to the truth file."""
        names = [ob.get("name", "obstacle") for ob in self.config.get("obstacles", [])]
        if not names:
            return
        total = dict.fromkeys(names, 0.0)
        f6 = np.zeros(6)
        for k in range(self.data.ncon):
            c = self.data.contact[k]
            g = [mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, c.geom1),
                 mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, c.geom2)]
            hit = next((n for n in g if n in total), None)
            if hit is not None:
                mujoco.mj_contactForce(self.model, self.data, k, f6)
                total[hit] += abs(f6[0])
        h, limit = float(self.model.opt.timestep), float(self.config.get("force_limit", FORCE_LIMIT))
        for name, f in total.items():
            ep = self._contact.get(name)
            if ep is None and f > CONTACT_ON:
                ep = self._contact[name] = {"onset": t, "peak": f, "t_peak": t, "above_limit_s": 0.0, "impulse_Ns": 0.0}
                self._log(kind="contact", event="onset", obstacle=name, t=t, force=f)
            elif ep is not None:
                if f > ep["peak"]:
                    ep["peak"], ep["t_peak"] = f, t
                if f <= CONTACT_ON:
                    self._log(kind="contact", event="end", obstacle=name, t=t, **ep)
                    del self._contact[name]
                    continue
            if ep is not None:
                ep["above_limit_s"] += h if f > limit else 0.0
                ep["impulse_Ns"] += f * h

    def close_contacts(self) -> None:
        """When the server stops: each contact episode still going, with its figures so far (``"event": "open"``)."""
        for name, ep in list(self._contact.items()):
            self._log(kind="contact", event="open", obstacle=name, t=ep["t_peak"], **ep)
        self._contact.clear()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, default=1337)
    ap.add_argument("--config", help="the scene (JSON, module docstring)")
    ap.add_argument("--truth", required=True, help="where the ground truth goes (JSON lines)")
    ap.add_argument("--mjcf", help="also keep the MJCF built here")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    config = json.loads(Path(args.config).read_text()) if args.config else {}
    mjcf = Path(args.mjcf) if args.mjcf else Path(tempfile.mkdtemp(prefix="nsmo-fr3-")) / "fr3.xml"
    build_mjcf(config, mjcf)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    with open(args.truth, "w") as truth:
        sim = ScriptedSim(mjcf, config, truth)
        server = FrankaSimServer(host=args.host, port=args.port, physics_sim=sim, enable_gripper=False)
        sim.server = server
        print(f"nsmo franka-sim: FR3 from {mjcf} on {args.host}:{args.port}", flush=True)
        try:
            server.start()
        except KeyboardInterrupt:
            pass
        finally:
            server.stop()
            sim.close_contacts()
    return 0


if __name__ == "__main__":
    sys.exit(main())
