"""Joint names in the project's order and their limits, read from the generated URDF.

Order convention everywhere: q (14,) = left j1..7 then right j1..7; the grippers are
the ``finger_joint1`` of each hand (``finger_joint2`` mimics it).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shared.errors import RobotModelError
from shared.robot.mount import MountConfig

ARM_DOF = 7


def arm_joint_names(config: MountConfig = MountConfig()) -> tuple[str, ...]:
    """The 14 arm joints, left j1..7 then right j1..7."""
    return tuple(
        f"{prefix}joint{i}" for prefix in (config.left_prefix, config.right_prefix) for i in range(1, ARM_DOF + 1)
    )


def finger_joint_names(config: MountConfig = MountConfig()) -> tuple[str, ...]:
    """The driven finger joint of each hand (left, right); finger_joint2 mimics it."""
    return (f"{config.left_prefix}finger_joint1", f"{config.right_prefix}finger_joint1")


def tcp_frame_names(config: MountConfig = MountConfig()) -> tuple[str, str]:
    """Fixed TCP frames between the fingertips (left, right)."""
    return (f"{config.left_prefix}tcp", f"{config.right_prefix}tcp")


@dataclass(frozen=True)
class JointLimits:
    """Position (rad or m) and velocity (rad/s or m/s) limits, aligned with ``names``."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.names)
        for field in ("lower", "upper", "velocity"):
            arr = getattr(self, field)
            if arr.shape != (n,):
                raise RobotModelError(f"JointLimits.{field} has shape {arr.shape}, expected ({n},)")
            arr.setflags(write=False)
        if np.any(self.lower > self.upper) or np.any(self.velocity <= 0):
            raise RobotModelError("JointLimits need lower <= upper and velocity > 0")

    def clip(self, q: np.ndarray) -> np.ndarray:
        """``q`` clipped into the position limits."""
        return np.clip(q, self.lower, self.upper)


def joint_limits(urdf_path: Path, names: tuple[str, ...]) -> JointLimits:
    """Parse ``<limit lower upper velocity>`` of ``names`` (in that order) from a URDF."""
    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotModelError(f"cannot read URDF {urdf_path}: {exc}") from exc
    joints = {j.get("name"): j for j in root.findall("joint")}
    rows = []
    for name in names:
        joint = joints.get(name)
        limit = joint.find("limit") if joint is not None else None
        if limit is None:
            known = sorted(n for n, j in joints.items() if j.find("limit") is not None)
            raise RobotModelError(f"joint {name!r} with <limit> not in {urdf_path}; known: {known}")
        rows.append((float(limit.get("lower")), float(limit.get("upper")), float(limit.get("velocity"))))
    table = np.array(rows, dtype=float).reshape(len(names), 3)
    return JointLimits(names=names, lower=table[:, 0].copy(), upper=table[:, 1].copy(), velocity=table[:, 2].copy())


def arm_joint_limits(urdf_path: Path, config: MountConfig = MountConfig()) -> JointLimits:
    """Limits of the 14 arm joints in the project's order."""
    return joint_limits(urdf_path, arm_joint_names(config))


def finger_joint_limits(urdf_path: Path, config: MountConfig = MountConfig()) -> JointLimits:
    """Limits of the two driven finger joints (per finger travel, m)."""
    return joint_limits(urdf_path, finger_joint_names(config))
