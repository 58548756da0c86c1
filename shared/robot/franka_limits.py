"""Per-model joint limits of the Franka arms (Panda, FR3): the one table everything imports.

Why a table and not only the URDF: the IK and the simulator read position and velocity
limits from the generated URDF, but a driver also needs acceleration and jerk, and the
URDFs do not agree with the datasheets (example-robot-data's Panda URDF is the
datasheet; franka_description's FR3 URDF is wider than the FR3 datasheet). The
datasheet is what the robot enforces, so it is the source here.

Sources (Franka's "Robot and interface specifications", control parameters page):
- Panda ("Limits for Panda"): q_min/q_max, dq_max, ddq_max, dddq_max. The same numbers
  are libfranka's ``kMaxJoint*`` rate-limiting constants and what franky reports as
  ``Robot.joint_velocity_limit`` / ``joint_acceleration_limit`` / ``joint_jerk_limit``.
- FR3 ("Limits for Franka Research 3"): q_min/q_max, dq_max (the maximum of its
  position-dependent velocity limit; the robot lowers it near the position limits),
  ddq_max 10 rad/s^2 and dddq_max 5000 rad/s^3 for every joint.

Kinematics (link lengths, joint axes, TCP offset) are identical for both models; only
these limits differ (``tests/unit/test_franka_limits.py`` compares the two URDFs).
"""

from __future__ import annotations

import enum
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from shared.errors import ConfigError, RobotModelError

ARM_JOINTS = 7


class FrankaModel(enum.StrEnum):
    """The arm models a cell can be built from."""

    PANDA = "panda"
    FR3 = "fr3"


def franka_model(name: str) -> FrankaModel:
    """The model named ``name`` (case-insensitive), or ConfigError listing the valid ones."""
    try:
        return FrankaModel(str(name).lower())
    except ValueError:
        raise ConfigError(
            f"unknown robot model {name!r}; valid: {', '.join(m.value for m in FrankaModel)}"
        ) from None


@dataclass(frozen=True)
class ArmLimits:
    """Joint limits of one arm, j1..j7: position [rad], velocity [rad/s],
    acceleration [rad/s^2], jerk [rad/s^3]."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...]

    def __post_init__(self) -> None:
        for name in ("lower", "upper", "velocity", "acceleration", "jerk"):
            values = getattr(self, name)
            if len(values) != ARM_JOINTS or not np.all(np.isfinite(values)):
                raise RobotModelError(f"ArmLimits.{name} needs {ARM_JOINTS} finite values, got {values}")
        if np.any(np.array(self.lower) >= np.array(self.upper)):
            raise RobotModelError("ArmLimits need lower < upper for every joint")
        for name in ("velocity", "acceleration", "jerk"):
            if min(getattr(self, name)) <= 0:
                raise RobotModelError(f"ArmLimits.{name} must be > 0 for every joint")

    def array(self, name: str) -> np.ndarray:
        """One of the limit vectors as a (7,) float array."""
        return np.array(getattr(self, name), dtype=float)

    def narrowed(self, *, lower: np.ndarray | None = None, upper: np.ndarray | None = None,
                 velocity: np.ndarray | None = None) -> ArmLimits:
        """These limits, tightened (never widened) by another source, e.g. the robot's own URDF."""
        def tighter(mine: tuple[float, ...], other: np.ndarray | None, pick) -> tuple[float, ...]:
            return mine if other is None else tuple(float(v) for v in pick(np.array(mine), other))

        return ArmLimits(
            lower=tighter(self.lower, lower, np.maximum),
            upper=tighter(self.upper, upper, np.minimum),
            velocity=tighter(self.velocity, velocity, np.minimum),
            acceleration=self.acceleration,
            jerk=self.jerk,
        )


PANDA_LIMITS = ArmLimits(
    lower=(-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973),
    upper=(2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973),
    velocity=(2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100),
    acceleration=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
    jerk=(7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
)

FR3_LIMITS = ArmLimits(
    lower=(-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159),
    upper=(2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159),
    velocity=(2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26),
    acceleration=(10.0,) * ARM_JOINTS,
    jerk=(5000.0,) * ARM_JOINTS,
)

_LIMITS = {FrankaModel.PANDA: PANDA_LIMITS, FrankaModel.FR3: FR3_LIMITS}


def arm_limits(model: FrankaModel | str) -> ArmLimits:
    """The datasheet limits of ``model`` ('panda' or 'fr3')."""
    return _LIMITS[franka_model(model)]


@dataclass(frozen=True)
class UrdfArm:
    """What a robot's own URDF (libfranka serves it) says about the arm."""

    robot_name: str
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    @property
    def model(self) -> FrankaModel | None:
        """The model the robot names itself, when it is one we know."""
        try:
            return FrankaModel(self.robot_name.lower())
        except ValueError:
            return None


def parse_arm_urdf(text: str) -> UrdfArm:
    """Read the robot name and the limits of ``[prefix]joint1..7`` from URDF text.

    The joints are found by suffix (``joint1``, ``fr3_joint1``, ``panda_joint1``) so
    any Franka description works. Raises RobotModelError when one is missing.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise RobotModelError(f"the robot's URDF does not parse: {error}") from None
    rows = []
    joints = root.findall("joint")
    for i in range(1, ARM_JOINTS + 1):
        match = [j for j in joints if (j.get("name") or "").split("_")[-1] == f"joint{i}"]
        limit = match[0].find("limit") if match else None
        if limit is None:
            raise RobotModelError(f"the robot's URDF has no joint{i} with <limit>")
        rows.append([float(limit.get(key, "nan")) for key in ("lower", "upper", "velocity")])
    table = np.array(rows)
    if not np.all(np.isfinite(table)):
        raise RobotModelError("the robot's URDF has a joint limit that is not a number")
    return UrdfArm(root.get("name", ""), table[:, 0], table[:, 1], table[:, 2])
