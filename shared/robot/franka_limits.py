"""Franka's documented joint motion limits, one frozen record per arm model.

A real Franka aborts the motion when its 1 kHz joint stream leaves these limits, so
whatever drives the simulated arm the way a Franka is driven must keep to the same
numbers. They are the manufacturer's, not the URDF's: a
URDF carries position and velocity limits only, never acceleration or jerk.

Source for the Panda (Franka Emika Robot, "FER"): Franka's FCI documentation, page "Robot
and interface specifications" (newer editions: "Control Interface Specification and Robot
Limits"), section "Limits for Panda" / "Limits for Franka Emika Robot (FER)", whose joint
velocity, acceleration and jerk limits are the "necessary conditions" of a joint stream;
libfranka's ``include/franka/rate_limiting.h`` carries the same numbers
(``kMaxJointJerk``, ``kMaxJointAcceleration`` and, before velocity limits became
position-dependent, ``kMaxJointVelocity``, each minus a 1e-3 margin).
The position and velocity limits equal those in example-robot-data's Panda URDF, the
model the IK and the sim load (a test checks it).

Source for the FR3 (Franka Research 3): the same page, section "Limits for Franka Research
3": q_min/q_max, dq_max (the maximum of its position-dependent velocity limit; the robot
lowers it near the position limits), ddq_max 10 rad/s^2 and dddq_max 5000 rad/s^3 for
every joint. franka_description's FR3 URDF (what an FR3 serves over libfranka) is wider
than this; the Panda's and the FR3's kinematics (joint origins, axes, TCP) are the same,
only these limits differ (``tests/unit/test_franka_cell.py`` compares the two URDFs).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from shared.errors import ConfigError, RobotModelError
from shared.robot.limits import ARM_DOF

Joint7 = tuple[float, float, float, float, float, float, float]


@dataclass(frozen=True)
class FrankaLimits:
    """Per-joint limits j1..j7 of one Franka arm model (rad, rad/s, rad/s², rad/s³)."""

    model: str
    lower_rad: Joint7
    upper_rad: Joint7
    velocity_rad_s: Joint7
    acceleration_rad_s2: Joint7
    jerk_rad_s3: Joint7

    def __post_init__(self) -> None:
        for name in ("lower_rad", "upper_rad", "velocity_rad_s", "acceleration_rad_s2", "jerk_rad_s3"):
            values = getattr(self, name)
            if len(values) != ARM_DOF or not all(math.isfinite(v) for v in values):
                raise ConfigError(f"{self.model}: {name} needs {ARM_DOF} finite values, got {values}")
        for name in ("velocity_rad_s", "acceleration_rad_s2", "jerk_rad_s3"):
            if min(getattr(self, name)) <= 0:
                raise ConfigError(f"{self.model}: {name} must be > 0, got {getattr(self, name)}")
        if any(lo >= hi for lo, hi in zip(self.lower_rad, self.upper_rad)):
            raise ConfigError(f"{self.model}: lower_rad must be below upper_rad")

    def array(self, name: str) -> np.ndarray:
        """One of the limit vectors (a field name, e.g. ``velocity_rad_s``) as a (7,) array."""
        return np.array(getattr(self, name), dtype=float)

    def narrowed(self, *, lower: np.ndarray | None = None, upper: np.ndarray | None = None,
                 velocity: np.ndarray | None = None, acceleration: np.ndarray | None = None,
                 jerk: np.ndarray | None = None) -> FrankaLimits:
        """These limits, tightened (never widened) by another source, e.g. the robot's own
        URDF or the client library's caps."""
        def tighter(mine: Joint7, other: np.ndarray | None, pick) -> Joint7:
            return mine if other is None else tuple(float(v) for v in pick(np.array(mine), other))

        return dataclasses.replace(
            self,
            lower_rad=tighter(self.lower_rad, lower, np.maximum),
            upper_rad=tighter(self.upper_rad, upper, np.minimum),
            velocity_rad_s=tighter(self.velocity_rad_s, velocity, np.minimum),
            acceleration_rad_s2=tighter(self.acceleration_rad_s2, acceleration, np.minimum),
            jerk_rad_s3=tighter(self.jerk_rad_s3, jerk, np.minimum),
        )


PANDA = FrankaLimits(
    model="panda",
    lower_rad=(-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973),
    upper_rad=(2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973),
    velocity_rad_s=(2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61),
    acceleration_rad_s2=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
    jerk_rad_s3=(7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
)
"""Franka Emika Panda (FER), the arm example-robot-data models and the sim simulates."""

FR3 = FrankaLimits(
    model="fr3",
    lower_rad=(-2.7437, -1.7837, -2.9007, -3.0421, -2.8065, 0.5445, -3.0159),
    upper_rad=(2.7437, 1.7837, 2.9007, -0.1518, 2.8065, 4.5169, 3.0159),
    velocity_rad_s=(2.62, 2.62, 2.62, 2.62, 5.26, 4.18, 5.26),
    acceleration_rad_s2=(10.0,) * ARM_DOF,
    jerk_rad_s3=(5000.0,) * ARM_DOF,
)
"""Franka Research 3, the arm a lab buys today (franky-sim simulates it)."""

MODELS: dict[str, FrankaLimits] = {PANDA.model: PANDA, FR3.model: FR3}


class FrankaModel(enum.StrEnum):
    """The arm models a cell can be built from (``robot.model``)."""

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


def for_model(name: str) -> FrankaLimits:
    """The limits of the arm model ``name`` (case-insensitive)."""
    try:
        return MODELS[name.lower()]
    except KeyError:
        raise ConfigError(f"no Franka limits for model {name!r}; valid: {', '.join(sorted(MODELS))}") from None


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
    for i in range(1, ARM_DOF + 1):
        match = [j for j in joints if (j.get("name") or "").split("_")[-1] == f"joint{i}"]
        limit = match[0].find("limit") if match else None
        if limit is None:
            raise RobotModelError(f"the robot's URDF has no joint{i} with <limit>")
        rows.append([float(limit.get(key, "nan")) for key in ("lower", "upper", "velocity")])
    table = np.array(rows)
    if not np.all(np.isfinite(table)):
        raise RobotModelError("the robot's URDF has a joint limit that is not a number")
    return UrdfArm(root.get("name", ""), table[:, 0], table[:, 1], table[:, 2])
