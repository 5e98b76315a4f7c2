"""Robot catalog: every listed robot loads, example-robot-data found from its distribution."""

import warnings

import numpy as np
import pytest

import nsmo
from nsmo.model.catalog import CATALOG, example_robot_data_dir, robot_urdf_path


@pytest.mark.parametrize("name", list(CATALOG))
def test_every_catalog_robot_loads_without_missing_meshes(name):
    with warnings.catch_warnings():
        warnings.simplefilter("error", nsmo.MissingMeshWarning)
        robot = nsmo.load_robot(name)
    assert robot.n >= 2
    q = robot.neutral()
    M = robot.mass_matrix(q)
    assert np.linalg.eigvalsh(M).min() > 0
    robot.frame_position(q)  # the default end effector exists


def test_example_robot_data_found_through_metadata():
    share = example_robot_data_dir()
    assert (share / "example-robot-data" / "robots").is_dir()
    assert robot_urdf_path("ur5").is_file()


def test_catalog_dimensions():
    assert nsmo.load_robot("ur5").n == 6
    panda = nsmo.load_robot("panda")
    assert panda.n == 7 and all(j.startswith("panda_joint") for j in panda.joint_names)
    # the second finger mimics the first: kept actuated it would be an independent joint, which is refused
    with pytest.raises(nsmo.UrdfError, match=r"\['panda_finger_joint2'\] follow another joint"):
        nsmo.load_robot("panda", joints=None)
    assert nsmo.load_robot("panda", joints=[*panda.joint_names, "panda_finger_joint1"]).n == 8
    assert nsmo.load_robot("double_pendulum").n == 2


def test_load_robot_accepts_a_path():
    robot = nsmo.load_robot(str(robot_urdf_path("paper_2dof")))
    assert robot.n == 2 and robot.end_effector == "end_effector"  # the sidecar was read
