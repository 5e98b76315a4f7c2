"""A URDF that would load silently wrong is refused, naming the link or joint and the value."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import nsmo

BASE = """<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="{lower}" upper="1.5" effort="10" velocity="3"/>
    <dynamics damping="{damping}"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0.2 0 0"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="5" velocity="3"/>{mimic}
  </joint>
  <link name="l2">{l2}</link>{extra}
</robot>
"""
L2 = '<inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>'
GOOD = dict(lower="-1.5", damping="0.1", mass="1.0", ixx="0.005", mimic="", l2=L2, extra="")


def load(tmp_path, **kw):
    p = tmp_path / "arm.urdf"
    p.write_text(BASE.format(**{**GOOD, **kw}))
    return nsmo.Robot.from_urdf(p)


def test_the_good_arm_loads(tmp_path):
    assert load(tmp_path).n == 2


@pytest.mark.parametrize("kw, match", [
    (dict(mass="-2"), r"link 'l1' <mass>: value='-2' is negative"),
    (dict(mass="abc"), r"link 'l1' <mass>: value='abc' is not a number"),
    (dict(mass="nan"), r"link 'l1' <mass>: value='nan' is not a finite number"),
    (dict(ixx="-0.01"), r"link 'l1': the inertia tensor is not positive semidefinite"),
    (dict(ixx="0.05"), r"link 'l1': the principal moments .* break the triangle inequality"),
    (dict(lower="2.0"), r"joint 'j1' <limit>: lower=2 > upper=1.5"),
    (dict(damping="-1"), r"joint 'j1' <dynamics>: damping='-1' is negative"),
    (dict(damping="lots"), r"joint 'j1' <dynamics>: damping='lots' is not a number"),
    (dict(l2=""), r"mass matrix is singular .* joint 'j2' moves no mass .* link 'l2'"),
    (dict(mimic='<mimic joint="j1"/>'), r"joint\(s\) \['j2'\] follow another joint \(<mimic> of \['j1'\]\)"),
    (dict(extra='<link name="l2"/>'), r"link name\(s\) \['l2'\] appear more than once"),
    (dict(extra='<joint name="j2" type="fixed"><parent link="l2"/><child link="l3"/></joint><link name="l3"/>'),
     r"joint name\(s\) \['j2'\] appear more than once"),
    (dict(extra='<joint name="j3" type="fixed"><parent link="nowhere"/><child link="l3"/></joint><link name="l3"/>'),
     r"joint 'j3': its parent link 'nowhere' is not a <link>"),
    (dict(extra='<joint name="j3" type="fixed"><parent link="base"/><child link="l2"/></joint>'),
     r"link 'l2' is the child of two joints \('j2' and 'j3'\): a kinematic loop"),
])
def test_wrong_urdfs_are_named(tmp_path, kw, match):
    with pytest.raises(nsmo.UrdfError, match=match):
        load(tmp_path, **kw)


def test_a_revolute_joint_needs_limits(tmp_path):
    text = BASE.format(**GOOD).replace('<limit lower="-1" upper="1" effort="5" velocity="3"/>', "")
    (tmp_path / "a.urdf").write_text(text)
    with pytest.raises(nsmo.UrdfError, match=r"joint 'j2' \(revolute\) has no <limit"):
        nsmo.Robot.from_urdf(tmp_path / "a.urdf")


def test_sidecar_names_its_file_for_unknown_names(tmp_path):
    (tmp_path / "arm.urdf").write_text(BASE.format(**GOOD))
    (tmp_path / "arm.toml").write_text('end_effector = "tip"\n')
    with pytest.raises(nsmo.UnknownNameError, match=r"unknown frame 'tip' in '.*arm.toml' key 'end_effector"):
        nsmo.Robot.from_urdf(tmp_path / "arm.urdf")
    (tmp_path / "arm.toml").write_text('joints = ["j1", "j9"]\n')
    with pytest.raises(nsmo.UnknownNameError, match=r"unknown joint 'j9' in '.*arm.toml' key 'joints"):
        nsmo.Robot.from_urdf(tmp_path / "arm.urdf")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=400) | st.text(max_size=400).map(str.encode))
def test_any_bytes_give_a_robot_or_an_nsmo_error(tmp_path, data):
    p = tmp_path / "fuzz.urdf"
    p.write_bytes(data)
    try:
        nsmo.Robot.from_urdf(p, sidecar=False)
    except nsmo.NsmoError:
        pass


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mass=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5)),
       ixx=st.one_of(st.floats(-1, 1), st.text(max_size=4)), lower=st.floats(-5, 5))
def test_any_inertial_values_give_a_valid_robot_or_an_nsmo_error(tmp_path, mass, ixx, lower):
    try:
        robot = load(tmp_path, mass=str(mass).replace('"', ""), ixx=str(ixx).replace('"', "").replace("<", ""),
                     lower=str(lower))
    except nsmo.NsmoError:
        return
    M = robot.mass_matrix(robot.neutral())
    assert np.linalg.eigvalsh(M).min() > 0                                 # what loads is physical


def test_a_payload_inertia_no_rigid_body_has_is_refused():
    """Issue 26 item 8: a payload's inertia was checked for PSD but not for the triangle inequality."""
    import nsmo

    arm = nsmo.load_robot("ur5")
    with pytest.raises(nsmo.ConfigError, match=r"payload.inertia.*break I1 \+ I2 >= I3"):
        arm.modified(payload={"frame": "tool0", "mass": 1.0, "com": [0, 0, 0], "inertia": [0.001, 0.001, 0.01]})
    ok = arm.modified(payload={"frame": "tool0", "mass": 1.0, "com": [0, 0, 0], "inertia": [0.001, 0.001, 0.002]})
    assert ok.payload["mass"] == 1.0
