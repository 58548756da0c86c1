"""Motive's y-up capture frame to the robot world frame (z up, x toward the receiver).

``p_robot = rotation @ p_motive + translation_m``. The default rotation is +90 deg
about x (Motive y -> robot z, Motive z -> robot -y), which keeps Motive's x as the
robot's x: set Motive's ground plane so that its +x points from the robot to the
receiver, then measure ``translation_m`` (the robot origin, the floor point under
the midpoint of the arm bases, seen in Motive, rotated) once per installation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.errors import ConfigError

Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True, eq=False)
class MotiveToRobot:
    """A rigid transform from Motive coordinates [m] to the robot world frame [m]."""

    rotation: NDArray[np.float64] = field(default_factory=lambda: Y_UP_TO_Z_UP.copy())
    translation_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        rotation = np.array(self.rotation, dtype=np.float64)
        translation = np.array(self.translation_m, dtype=np.float64).reshape(-1)
        if rotation.shape != (3, 3) or not np.all(np.isfinite(rotation)):
            raise ConfigError(f"calibration rotation must be a finite 3x3 matrix, got {self.rotation!r}")
        if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6) or np.linalg.det(rotation) < 0.0:
            raise ConfigError("calibration rotation must be a proper rotation (orthonormal, det +1)")
        if translation.shape != (3,) or not np.all(np.isfinite(translation)):
            raise ConfigError(f"calibration translation_m must be 3 finite numbers, got {self.translation_m!r}")
        rotation.setflags(write=False)
        translation.setflags(write=False)
        object.__setattr__(self, "rotation", rotation)
        object.__setattr__(self, "translation_m", translation)

    def position(self, motive_m: ArrayLike) -> NDArray[np.float64]:
        """A Motive position (or (N, 3) positions) in the robot world frame."""
        return np.asarray(motive_m, dtype=np.float64) @ self.rotation.T + self.translation_m
