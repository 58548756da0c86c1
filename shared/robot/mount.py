"""Where and how the two Panda arms are mounted on the robot's torso.

Default: both arms hang *inverted* from a shoulder bar (base z axis pointing down),
so joint 2 acts as a shoulder, joint 4 as an elbow bending forward and the hands
meet in front of the torso at chest height, like a person holding an object out.
The right arm is the mirror image of the left one in the world xz-plane.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from shared.errors import ConfigError

_MIRROR_Y = np.diag([1.0, -1.0, 1.0])


@dataclass(frozen=True)
class MountConfig:
    """Mounting of the two arms in the robot world frame (z up, x toward receiver).

    base_height_m: height of each arm's link0 origin above the floor.
    base_spacing_m: distance along y between the two bases (left at +y/2).
    left_base_rpy_rad: URDF roll-pitch-yaw (fixed axes X, Y, Z) of the left base;
        the right base uses the mirror image. (pi, 0, 0) hangs the arm straight down;
        the default's pitch of 0.35 rad tilts the hung base away from the receiver, which
        keeps the shoulders clear of their speed limits on the high reach to a tall
        person (docs/robot.md, "Why the hung bases are tilted").
    collision: "primitive" (spheres/cylinders, fast and robust distances) or
        "mesh" (the wheel's collision STL meshes).
    model: the arms, "panda" or "fr3": same kinematics, different joint limits
        (``shared.robot.franka_limits``); the generated URDF carries that model's limits
        (an unknown model is refused there, with the valid ones).
    """

    base_height_m: float = 1.45
    base_spacing_m: float = 0.5
    base_x_m: float = 0.0
    left_base_rpy_rad: tuple[float, float, float] = (math.pi, 0.35, 0.0)
    left_prefix: str = "left_"
    right_prefix: str = "right_"
    collision: str = "primitive"
    model: str = "panda"

    def __post_init__(self) -> None:
        if not 0.3 <= self.base_height_m <= 2.5:
            raise ConfigError(f"base_height_m={self.base_height_m} outside [0.3, 2.5] m")
        if not 0.2 <= self.base_spacing_m <= 2.0:
            raise ConfigError(f"base_spacing_m={self.base_spacing_m} outside [0.2, 2.0] m")
        if len(self.left_base_rpy_rad) != 3 or not all(math.isfinite(a) for a in self.left_base_rpy_rad):
            raise ConfigError(f"left_base_rpy_rad must be 3 finite angles, got {self.left_base_rpy_rad}")
        if not self.left_prefix or not self.right_prefix or self.left_prefix == self.right_prefix:
            raise ConfigError(
                f"left_prefix/right_prefix must be distinct and non-empty, got "
                f"{self.left_prefix!r}/{self.right_prefix!r}"
            )
        if self.collision not in ("primitive", "mesh"):
            raise ConfigError(f"collision={self.collision!r}; valid: 'primitive', 'mesh'")

    def as_dict(self) -> dict[str, object]:
        """Plain mapping, stable across runs (used for the cache key)."""
        data = asdict(self)
        data["left_base_rpy_rad"] = [float(a) for a in self.left_base_rpy_rad]
        return data


def base_rotation(config: MountConfig, side: str) -> np.ndarray:
    """Rotation matrix world <- base for ``side`` in {'left', 'right'}."""
    from scipy.spatial.transform import Rotation  # only when a URDF is generated: the ik service starts ~0.3 s sooner

    rot_left = Rotation.from_euler("xyz", config.left_base_rpy_rad).as_matrix()
    if side == "left":
        return rot_left
    if side == "right":
        return _MIRROR_Y @ rot_left @ _MIRROR_Y
    raise ConfigError(f"side={side!r}; valid: 'left', 'right'")


def base_rpy(config: MountConfig, side: str) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw of the base of ``side``."""
    from scipy.spatial.transform import Rotation

    rpy = Rotation.from_matrix(base_rotation(config, side)).as_euler("xyz")
    return (float(rpy[0]), float(rpy[1]), float(rpy[2]))


def arm_base_positions(config: MountConfig = MountConfig()) -> tuple[np.ndarray, np.ndarray]:
    """World positions (m) of the left and right link0 origins."""
    half = 0.5 * config.base_spacing_m
    left = np.array([config.base_x_m, half, config.base_height_m])
    right = np.array([config.base_x_m, -half, config.base_height_m])
    return left, right
