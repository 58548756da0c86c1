"""The paper's comparison controller: each step, move the hands straight toward the
receiver's hands, no faster than a speed limit, stopping a standoff short of them.

Face to face, the robot's left hand meets the receiver's right hand (both on +y in the
robot world frame) and the robot's right meets the receiver's left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class StraightLineController:
    """Pure step function of the baseline (no state): next position of one hand."""

    speed_limit_mps: float = 0.5
    standoff_m: float = 0.15

    def __post_init__(self) -> None:
        if not self.speed_limit_mps > 0 or not self.standoff_m >= 0:
            raise ValueError("speed_limit_mps must be > 0 and standoff_m >= 0")

    def next_position(self, hand: NDArray[np.float64], target: NDArray[np.float64], dt_s: float) -> NDArray[np.float64]:
        """Step along hand->target by at most speed*dt, never closer than the standoff."""
        offset = target - hand
        dist = float(np.linalg.norm(offset))
        step = min(self.speed_limit_mps * dt_s, max(dist - self.standoff_m, 0.0))
        return hand if dist < 1e-12 else hand + offset * (step / dist)

    def arrived(self, hand: NDArray[np.float64], target: NDArray[np.float64], tol_m: float = 0.01) -> bool:
        return float(np.linalg.norm(target - hand)) <= self.standoff_m + tol_m
