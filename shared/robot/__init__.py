"""The bimanual Panda model: mount, generated URDF, joint names and limits."""

from shared.robot.assets import panda_description_dir
from shared.robot.collision_pairs import arm_collision_links, between_arm_pairs, within_arm_exclusions
from shared.robot.limits import (
    ARM_DOF,
    JointLimits,
    arm_joint_limits,
    arm_joint_names,
    finger_joint_limits,
    finger_joint_names,
    joint_limits,
    tcp_frame_names,
)
from shared.robot.model import ROOT_LINK, bimanual_urdf, build_urdf_tree, config_hash
from shared.robot.mount import MountConfig, arm_base_positions, base_rotation
from shared.robot.posture import REST_LEFT_RAD, mirror_arm, rest_posture

__all__ = [
    "ARM_DOF",
    "ROOT_LINK",
    "JointLimits",
    "MountConfig",
    "REST_LEFT_RAD",
    "arm_base_positions",
    "arm_collision_links",
    "arm_joint_limits",
    "arm_joint_names",
    "base_rotation",
    "between_arm_pairs",
    "bimanual_urdf",
    "build_urdf_tree",
    "config_hash",
    "finger_joint_limits",
    "finger_joint_names",
    "joint_limits",
    "mirror_arm",
    "panda_description_dir",
    "rest_posture",
    "tcp_frame_names",
    "within_arm_exclusions",
]
