"""Test data, checks and helpers that several test files share (imported as ``_shared``; tests/conftest.py puts this
folder on the path)."""

import numpy as np


#: A cart-pole: a prismatic joint and a continuous one, with a missing mesh.
CART_POLE = """<?xml version="1.0"?>
<robot name="cart_pole">
  <link name="world"/>
  <joint name="slide" type="prismatic">
    <parent link="world"/><child link="cart"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="100" velocity="3"/>
    <dynamics damping="0.7" friction="0.1"/>
  </joint>
  <link name="cart">
    <inertial><mass value="{mc}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="hinge" type="continuous">
    <parent link="cart"/><child link="pole"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="pole">
    <inertial>
      <origin xyz="0 0 -{l}"/>
      <mass value="{mp}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="{I}" iyz="0" izz="0.01"/>
    </inertial>
    <visual><geometry><mesh filename="meshes/missing_pole.stl"/></geometry></visual>
  </link>
</robot>
"""

#: A small valid scenario on the paper arm (a torque pulse).
GOOD = """
name = "tiny"
robot = "paper_2dof"
duration = 2.0
[reference]
amplitude = [0.5, 0.5]
omega = [1.0, 1.0]
[protection]
strategy = 1
tau_s = [0.9, 1.9]
[[events]]
name = "push"
kind = "torque"
start = 0.5
end = 0.7
torque = [2.0, 0.0]
shape = "pulse"
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


EVENT_KEYS = {"name": str, "kind": str, "detected": bool, "peak_force_N": float}


def check_schema(m):
    assert set(m["runs"]) == {"protected", "unprotected"}
    for run in m["runs"].values():
        assert isinstance(run["false_alarm_s"], float)
        for k in ("q", "v", "tau_d"):
            assert len(run["rms"][k]) == len(m["tau_s"])
        assert run["tracking_rms_weak"] is None or len(run["tracking_rms_weak"]) == len(m["tau_s"])
        for e in run["events"]:
            for key, typ in EVENT_KEYS.items():
                assert isinstance(e[key], typ), key
            assert e["kind"] in ("rope", "ball", "torque")
            for key in ("start", "end", "latency_s"):
                assert e[key] is None or isinstance(e[key], float)
            assert e["label"] in (None, "ball pushing", "rope pulling")


def run_nsmo(*args, timeout=300):
    """``nsmo ARGS`` in a subprocess (the live loop wants a main thread and signals of its own)."""
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "nsmo.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


class ConstantTorque:
    """A plant environment (:meth:`nsmo.sim.Plant.step`'s protocol) that applies one joint torque, always."""

    z = np.zeros(0)
    friction = None
    live = True

    def __init__(self, tau):
        self.tau = tau

    def event_torque(self, t, q, v, z, record=False):
        return self.tau, z
