"""Joint logs from ROS 1 and ROS 2 bags (sqlite3 or mcap), through the pure-Python ``rosbags`` package.

``sensor_msgs/msg/JointState`` messages on one topic (default ``/joint_states``) give
position, velocity and effort per joint, matched to the robot's joints **by name**, in any
order; joints the robot does not have (a gripper) are ignored, and messages that carry
none of the robot's joints (another group on the same topic) are skipped. Time is the
message's header stamp when it has one, else the time the bag received it.
No ROS installation is needed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import LogError
from .log import JointLog

__all__ = ["DEFAULT_TOPIC", "read_bag"]

DEFAULT_TOPIC = "/joint_states"


def read_bag(path: str | Path, joint_names: Sequence[str], *, topic: str = DEFAULT_TOPIC,
             effort: str = "tau") -> JointLog:
    """Read the robot's joints from the JointState messages of a bag.

    Args:
        path: A ROS 1 ``.bag`` file, or a ROS 2 bag folder (or its ``.db3`` / ``.mcap`` file).
        joint_names: The robot's joints (the log's columns, in this order).
        topic: The JointState topic.
        effort: What the messages' ``effort`` holds: ``"tau"`` (joint torques, the usual) or
            ``"current"`` (motor currents, converted later with the drive gains).

    Raises:
        LogError: No such topic, not JointState, a joint missing from the messages, too few messages.
    """
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:  # pragma: no cover
        raise LogError(path, "reading bags needs the 'rosbags' package (pip install rosbags)") from None
    path = Path(path)
    if not path.exists():
        raise LogError(path, "file or bag folder not found")
    if path.is_file() and path.suffix in (".db3", ".mcap"):
        path = path.parent
    if effort not in ("tau", "current"):
        raise LogError(path, f"effort {effort!r}: expected 'tau' or 'current'")
    names = list(joint_names)
    try:
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own error types per format
        raise LogError(path, f"cannot open as a ROS bag: {exc}") from None
    try:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            topics = sorted({f"{c.topic} ({c.msgtype})" for c in reader.connections})
            raise LogError(f"{path}: topic {topic}", f"not in the bag; topics: {topics}")
        kinds = {c.msgtype for c in conns}
        if kinds != {"sensor_msgs/msg/JointState"}:
            raise LogError(f"{path}: topic {topic}", f"has type {sorted(kinds)}, expected sensor_msgs/msg/JointState")
        t, q, v, e = [], [], [], []
        skipped, have_v, have_e = 0, True, True
        for conn, stamp, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            present = list(msg.name)
            if not any(j in present for j in names):
                skipped += 1
                continue
            missing = [j for j in names if j not in present]
            if missing:
                raise LogError(f"{path}: topic {topic}", f"message {len(t) + skipped} (t = {stamp * 1e-9:.6f} s) lacks "
                                                         f"joint(s) {missing}; it has {present}")
            idx = [present.index(j) for j in names]
            if len(msg.position) != len(present):
                raise LogError(f"{path}: topic {topic}", f"message {len(t) + skipped} (t = {stamp * 1e-9:.6f} s) has "
                                                         f"{len(msg.position)} positions for {len(present)} names")
            hs = msg.header.stamp
            t.append(hs.sec * 1_000_000_000 + hs.nanosec if (hs.sec or hs.nanosec) else stamp)   # integer ns
            q.append(np.asarray(msg.position, dtype=float)[idx])
            vel, eff = np.asarray(msg.velocity, dtype=float), np.asarray(msg.effort, dtype=float)
            have_v = have_v and vel.shape[0] == len(present)
            have_e = have_e and eff.shape[0] == len(present)
            v.append(vel[idx] if have_v else None)
            e.append(eff[idx] if have_e else None)
    finally:
        reader.close()
    if not t:
        raise LogError(f"{path}: topic {topic}", f"no message carries the robot's joints {names}")
    if not have_e:
        raise LogError(f"{path}: topic {topic}", "the messages have no effort for every joint: a log needs torques or currents")
    ns = np.asarray(t, dtype=np.int64)
    order = np.argsort(ns, kind="stable")                # messages are stored by receive time
    ns = ns[order]
    # Seconds from the first stamp, subtracted in integer nanoseconds: an epoch stamp (1.7e9 s) held as float64
    # resolves only 0.24 us, enough to make a 1 kHz log look non-uniform.
    notes = [f"{len(t)} JointState messages on {topic}; t from the first stamp, {ns[0] // 1_000_000_000}."
             f"{ns[0] % 1_000_000_000:09d} s"] + ([f"skipped {skipped} messages without the robot's joints"]
                                                 if skipped else [])
    arr = {effort: np.asarray(e)[order]}
    if have_v:
        arr["v"] = np.asarray(v)[order]
    return JointLog((ns - ns[0]) * 1e-9, np.asarray(q)[order], tuple(names), source=f"{path} ({topic})", notes=notes,
                    **arr)
