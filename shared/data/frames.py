"""Motive's y-up global frame versus the robot world frame.

Motive exports positions with y up and the two participants face to face along x.
The robot world frame is z up, x from the giver (the robot's place) toward the
receiver, origin on the floor under the giver's torso. Expressing human demonstrations
there means the learned model's positions are the robot's positions by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

R_ZUP_FROM_YUP: NDArray[np.float64] = np.array(
    [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]
)
"""Rotation taking Motive (x, y-up, z) to z-up (x, -z, y); proper (det = +1)."""


def yup_to_zup(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotate (..., 3) points from Motive's y-up frame to a z-up frame."""
    return np.asarray(points, dtype=float) @ R_ZUP_FROM_YUP.T


def zup_to_yup(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of :func:`yup_to_zup`."""
    return np.asarray(points, dtype=float) @ R_ZUP_FROM_YUP


def yaw_rotation(yaw_rad: float) -> NDArray[np.float64]:
    """Rotation about +z by ``yaw_rad``."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class WorldFromMotive:
    """Rigid transform p_world = R_yaw^T (R_zup p_motive - origin_zup_m).

    ``origin_zup_m`` is the floor point under the giver's torso (z-up Motive axes) and
    ``yaw_rad`` the heading from giver toward receiver in that frame.
    """

    origin_zup_m: NDArray[np.float64]
    yaw_rad: float

    def __post_init__(self) -> None:
        origin = np.asarray(self.origin_zup_m, dtype=float)
        if origin.shape != (3,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"origin_zup_m must be 3 finite numbers, got {self.origin_zup_m!r}")
        if not np.isfinite(self.yaw_rad):
            raise ValueError("yaw_rad must be finite")
        object.__setattr__(self, "origin_zup_m", origin)

    def apply(self, points_motive: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map (..., 3) Motive points into the robot world frame."""
        rotated = yup_to_zup(points_motive) - self.origin_zup_m
        return rotated @ yaw_rotation(self.yaw_rad)

    def inverse(self, points_world: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map (..., 3) robot-world points back to Motive's frame (used by the generator)."""
        zup = np.asarray(points_world, dtype=float) @ yaw_rotation(self.yaw_rad).T + self.origin_zup_m
        return zup_to_yup(zup)

    @classmethod
    def from_torsos(
        cls, giver_torso_motive: NDArray[np.float64], receiver_torso_motive: NDArray[np.float64]
    ) -> WorldFromMotive:
        """Origin on the floor under the giver's mean torso, x toward the receiver's torso."""
        giver = yup_to_zup(giver_torso_motive)
        receiver = yup_to_zup(receiver_torso_motive)
        heading = receiver[:2] - giver[:2]
        if np.linalg.norm(heading) < 1e-6:
            raise ValueError("giver and receiver torsos coincide; cannot orient the frame")
        origin = np.array([giver[0], giver[1], 0.0])
        return cls(origin_zup_m=origin, yaw_rad=float(np.arctan2(heading[1], heading[0])))
