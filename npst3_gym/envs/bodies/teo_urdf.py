"""Writes the URDF of the TEO humanoid's left arm (6 DoF) on a static body, from public kinematic facts.

``python -m npst3_gym.envs.bodies.teo_urdf`` regenerates ``npst3_gym/envs/assets/teo_left_arm.urdf``.
No file of the robot's own repositories is copied: every number below is a fact from the TEO
developer manual and configuration files of UC3M RoboticsLab, collected in the project's
robot fact sheet (sources, by repository and path):

- [S1] roboticslab-uc3m/teo-developer-manual: ``docs/csv/lengths.csv``, ``dh-leftArm.csv``,
  ``dh-root-leftArm.csv``, ``dh-fetch.csv``, ``motores-motores.csv`` (soft limits),
  ``dynamic_info_relative.csv`` (masses);
- [S3] roboticslab-uc3m/teo-configuration-files: ``share/contexts/kinematics/teo-fixedTrunk-leftArm-fetch.ini``
  (the arm base H0 and the hand TCP), ``share/robots/teo/nodes/id21..26-ipos.ini`` (soft limits);
- the chest's extent from the torso mesh of roboticslab-uc3m/teo-bullet-models, placed as in its URDF
  (only the bounding box is used).

Frames: the base link is TEO's ``RootWaist`` frame (x forward, y to the robot's left, z up),
fixed in the world. At zero joint angles both arms hang straight down. The left arm's three
shoulder axes meet at S = (0, 0.34692, 0.4982) m; the elbow is 0.32901 m below S, the wrist
0.215 m below the elbow (the DH value used on the real robot; other models use 0.202), and the
hand TCP ("fetch" tool) 0.1875 m below the wrist (0.090 to the force sensor + 0.0975). Joint
axes at zero, in order: shoulder pitch +y, shoulder roll +x, humeral yaw +z, elbow pitch +y,
forearm yaw +z, wrist pitch +y, each positive by the right-hand rule. Joint efforts (30 N m
shoulder and elbow, 15 N m wrist) are estimates (motor constant x gear ratio); the velocity limit
is the drivers' 50 deg/s. The rest of the body (trunk, head, right arm, legs) is static
primitive shapes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

#: Where the generated URDF lives in the package.
URDF_PATH = Path(__file__).resolve().parents[1] / "assets" / "teo_left_arm.urdf"

SHOULDER_M = (0.0, 0.34692, 0.4982)
UPPER_ARM_M = 0.32901
FOREARM_M = 0.215
WRIST_TO_TCP_M = 0.090 + 0.0975
ARM_RADIUS_M = 0.035
#: The proposed home, deg: hand in front of the upper chest (TCP at about (0.408, 0.347, 0.425) m).
HOME_DEG = (-20.0, 0.0, 0.0, -90.0, 0.0, -40.0)
VELOCITY_LIMIT_RAD_S = math.radians(50.0)


@dataclass(frozen=True)
class Joint:
    name: str
    axis: tuple[float, float, float]
    origin: tuple[float, float, float]
    lower_deg: float
    upper_deg: float
    effort: float
    child: str
    mass: float
    length: float  # of the child's cylinder, below the joint (m); 0 for none


JOINTS: tuple[Joint, ...] = (
    Joint("FrontalLeftShoulder", (0, 1, 0), SHOULDER_M, -96.8, 113.2, 30.0, "LeftFrontalShoulder", 2.0, 0.0),
    Joint("SagittalLeftShoulder", (1, 0, 0), (0, 0, 0), -23.9, 76.5, 30.0, "LeftSagittalShoulder", 1.0, 0.0),
    Joint("AxialLeftShoulder", (0, 0, 1), (0, 0, 0), -51.6, 84.1, 30.0, "LeftAxialShoulder", 1.0, UPPER_ARM_M),
    Joint("FrontalLeftElbow", (0, 1, 0), (0, 0, -UPPER_ARM_M), -101.1, 96.8, 30.0, "LeftFrontalElbow", 1.0, 0.0),
    Joint("AxialLeftWrist", (0, 0, 1), (0, 0, 0), -101.3, 76.4, 15.0, "LeftAxialWrist", 0.63149, FOREARM_M),
    Joint(
        "FrontalLeftWrist", (0, 1, 0), (0, 0, -FOREARM_M), -113.3, 61.3, 15.0, "LeftFrontalWrist", 1.17, WRIST_TO_TCP_M
    ),
)
TCP_LINK = "LeftHandTCP"


def _inertia(mass: float, length: float, radius: float = ARM_RADIUS_M) -> str:
    length = max(length, 0.05)
    ixx = mass * (3 * radius**2 + length**2) / 12
    izz = mass * radius**2 / 2
    return f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{ixx:.6g}" iyz="0" izz="{izz:.6g}"/>'


def _box(name: str, size: tuple[float, float, float], xyz: tuple[float, float, float], rgba: str) -> str:
    box = f'<geometry><box size="{size[0]:.4f} {size[1]:.4f} {size[2]:.4f}"/></geometry>'
    origin = f'<origin xyz="{xyz[0]:.4f} {xyz[1]:.4f} {xyz[2]:.4f}"/>'
    return (
        f'    <visual name="{name}">{origin}{box}<material name="{name}"><color rgba="{rgba}"/></material></visual>\n'
        f"    <collision>{origin}{box}</collision>\n"
    )


def _cylinder(length: float, radius: float, xyz: tuple[float, float, float], rgba: str, name: str) -> str:
    shape = f'<geometry><cylinder length="{length:.5f}" radius="{radius:.4f}"/></geometry>'
    origin = f'<origin xyz="{xyz[0]:.5f} {xyz[1]:.5f} {xyz[2]:.5f}"/>'
    return (
        f'    <visual name="{name}">{origin}{shape}<material name="{name}"><color rgba="{rgba}"/></material></visual>\n'
        f"    <collision>{origin}{shape}</collision>\n"
    )


def build_urdf() -> str:
    """The URDF text (deterministic)."""
    grey, blue, dark = "0.75 0.75 0.78 1", "0.25 0.45 0.85 1", "0.3 0.3 0.32 1"
    chest_x, chest_y, chest_z = (-0.048, 0.120), (-0.225, 0.225), (0.149, 0.547)
    base = (
        '  <link name="RootWaist">\n    <inertial><mass value="17.735"/>' + _inertia(17.735, 0.4, 0.2) + "</inertial>\n"
    )
    base += _box(
        "chest",
        (chest_x[1] - chest_x[0], chest_y[1] - chest_y[0], chest_z[1] - chest_z[0]),
        (sum(chest_x) / 2, 0.0, sum(chest_z) / 2),
        grey,
    )
    base += _box("pelvis", (0.16, 0.34, 0.16), (0.0, 0.0, 0.03), grey)
    base += _cylinder(0.10, 0.05, (0.0, 0.0, 0.6), dark, "neck")
    base += (
        '    <visual name="head"><origin xyz="0 0 0.72"/><geometry><sphere radius="0.11"/></geometry>'
        '<material name="head"><color rgba="0.75 0.75 0.78 1"/></material></visual>\n'
    )
    # static right arm, hanging (the mirror image of the left at zero)
    base += _cylinder(
        UPPER_ARM_M + FOREARM_M + WRIST_TO_TCP_M,
        ARM_RADIUS_M,
        (0.0, -SHOULDER_M[1], SHOULDER_M[2] - (UPPER_ARM_M + FOREARM_M + WRIST_TO_TCP_M) / 2),
        dark,
        "right_arm",
    )
    for side in (1, -1):  # legs: hip at (0, +-0.146, -0.092), 0.753 m to the sole
        base += _cylinder(0.753, 0.06, (0.0, side * 0.146, -0.092 - 0.753 / 2), dark, f"leg_{'l' if side > 0 else 'r'}")
    base += "  </link>\n"

    parts = [
        '<?xml version="1.0"?>',
        "<!-- Generated by python -m npst3_gym.envs.bodies.teo_urdf; do not edit. -->",
        '<robot name="teo_left_arm">',
        base,
    ]
    parent = "RootWaist"
    for joint in JOINTS:
        link = f'  <link name="{joint.child}">\n    <inertial><origin xyz="0 0 {-joint.length / 2:.5f}"/>'
        link += f'<mass value="{joint.mass}"/>{_inertia(joint.mass, joint.length)}</inertial>\n'
        if joint.length:
            link += _cylinder(joint.length, ARM_RADIUS_M, (0.0, 0.0, -joint.length / 2), blue, joint.child)
        link += "  </link>\n"
        parts.append(link)
        x, y, z = joint.origin
        parts.append(
            f'  <joint name="{joint.name}" type="revolute">\n'
            f'    <parent link="{parent}"/><child link="{joint.child}"/>\n'
            f'    <origin xyz="{x:.5f} {y:.5f} {z:.5f}" rpy="0 0 0"/>'
            f'<axis xyz="{joint.axis[0]} {joint.axis[1]} {joint.axis[2]}"/>\n'
            f'    <limit lower="{math.radians(joint.lower_deg):.6f}" upper="{math.radians(joint.upper_deg):.6f}" '
            f'effort="{joint.effort}" velocity="{VELOCITY_LIMIT_RAD_S:.6f}"/>\n'
            "  </joint>\n"
        )
        parent = joint.child
    parts.append(
        f'  <link name="{TCP_LINK}">\n    <inertial><mass value="0.01"/>{_inertia(0.01, 0.05, 0.01)}</inertial>\n'
        '    <visual><geometry><sphere radius="0.025"/></geometry><material name="tcp"><color rgba="0.9 0.3 0.2 1"/>'
        "</material></visual>\n  </link>\n"
        f'  <joint name="LeftHandTCPJoint" type="fixed">\n    <parent link="{parent}"/><child link="{TCP_LINK}"/>\n'
        f'    <origin xyz="0 0 {-WRIST_TO_TCP_M:.5f}" rpy="0 0 0"/>\n  </joint>\n'
    )
    parts.append("</robot>\n")
    return "\n".join(parts)


def write_urdf(path: Path = URDF_PATH) -> Path:
    """Write the URDF to ``path`` (default: the packaged asset)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(build_urdf())
    return path


if __name__ == "__main__":
    print(write_urdf())
