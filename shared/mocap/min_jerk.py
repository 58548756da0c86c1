"""Minimum-jerk point motion that re-plans every step toward a possibly moving goal.

Each step solves the quintic from the current position, velocity and
acceleration to the goal at rest at the segment's end time (Flash & Hogan 1985;
Hoff & Arbib 1993 for re-planning). Because the minimum-jerk solution is time
consistent, re-planning toward an unchanged goal reproduces the original bell-shaped
speed profile exactly, while a moving goal is followed without position,
velocity or acceleration jumps.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def quintic_to_rest(
    position: NDArray[np.float64],
    velocity: NDArray[np.float64],
    acceleration: NDArray[np.float64],
    goal: NDArray[np.float64],
    duration_s: float,
) -> NDArray[np.float64]:
    """Coefficients c0..c5 (rows) of the quintic reaching ``goal`` with zero velocity and acceleration."""
    t = duration_s
    delta = goal - position
    c3 = (20.0 * delta - 12.0 * velocity * t - 3.0 * acceleration * t**2) / (2.0 * t**3)
    c4 = (-30.0 * delta + 16.0 * velocity * t + 3.0 * acceleration * t**2) / (2.0 * t**4)
    c5 = (12.0 * delta - 6.0 * velocity * t - acceleration * t**2) / (2.0 * t**5)
    return np.stack([position, velocity, acceleration / 2.0, c3, c4, c5])


def evaluate_quintic(
    coefficients: NDArray[np.float64], t_s: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Position, velocity and acceleration of the quintic at ``t_s``."""
    c0, c1, c2, c3, c4, c5 = coefficients
    p = c0 + t_s * (c1 + t_s * (c2 + t_s * (c3 + t_s * (c4 + t_s * c5))))
    v = c1 + t_s * (2 * c2 + t_s * (3 * c3 + t_s * (4 * c4 + t_s * 5 * c5)))
    a = 2 * c2 + t_s * (6 * c3 + t_s * (12 * c4 + t_s * 20 * c5))
    return p, v, a


class MinJerkTracker:
    """One hand's smooth motion: position, velocity and acceleration advanced step by step.

    ``min_horizon_s`` floors the planning horizon so that once a segment's time
    is up the point still follows its goal smoothly instead of snapping to it.
    """

    def __init__(self, position: ArrayLike, *, min_horizon_s: float = 0.12) -> None:
        self.position = np.array(position, dtype=np.float64).reshape(3)
        self.velocity = np.zeros(3)
        self.acceleration = np.zeros(3)
        self._min_horizon_s = min_horizon_s

    def step(self, goal: NDArray[np.float64], remaining_s: float, dt_s: float) -> NDArray[np.float64]:
        """Advance ``dt_s`` toward ``goal`` due ``remaining_s`` from now; returns the new position."""
        if dt_s <= 0.0:
            return self.position.copy()
        horizon_s = max(remaining_s, self._min_horizon_s)
        coefficients = quintic_to_rest(self.position, self.velocity, self.acceleration, goal, horizon_s)
        self.position, self.velocity, self.acceleration = evaluate_quintic(coefficients, min(dt_s, horizon_s))
        return self.position.copy()
