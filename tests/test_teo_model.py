import math

import numpy as np
import pytest

from npst3_gym.envs.bodies.teo_urdf import HOME_DEG, URDF_PATH, build_urdf


def test_committed_urdf_is_the_generators_output():
    assert URDF_PATH.read_text() == build_urdf()


@pytest.mark.parametrize(
    ("joints_deg", "tcp_m"),
    [
        ((0, 0, 0, 0, 0, 0), (0.0, 0.347, -0.233)),  # arms down (homing pose)
        ((0, 0, 0, -90, 0, 0), (0.402, 0.347, 0.169)),  # the screw-theory example's start pose
        (HOME_DEG, (0.408, 0.347, 0.425)),  # our home H1, in front of the upper chest
    ],
)
def test_forward_kinematics_match_the_published_poses(joints_deg, tcp_m):
    import pybullet as p

    client = p.connect(p.DIRECT)
    try:
        robot = p.loadURDF(str(URDF_PATH), useFixedBase=True, physicsClientId=client)
        for joint, angle in enumerate(joints_deg):
            p.resetJointState(robot, joint, math.radians(angle), physicsClientId=client)
        tcp = p.getLinkState(robot, 6, computeForwardKinematics=True, physicsClientId=client)[4]
        np.testing.assert_allclose(tcp, tcp_m, atol=1.5e-3)
    finally:
        p.disconnect(physicsClientId=client)
