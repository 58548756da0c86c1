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


def quintic_to_rest(position: float, velocity: float, acceleration: float, goal: float,
                    duration_s: float) -> tuple[float, float, float, float, float, float]:
    """Coefficients c0..c5 of the quintic of one axis reaching ``goal`` with zero velocity
    and acceleration after ``duration_s``."""
    t = duration_s
    delta = goal - position
    c3 = (20.0 * delta - 12.0 * velocity * t - 3.0 * acceleration * t**2) / (2.0 * t**3)
    c4 = (-30.0 * delta + 16.0 * velocity * t + 3.0 * acceleration * t**2) / (2.0 * t**4)
    c5 = (12.0 * delta - 6.0 * velocity * t - acceleration * t**2) / (2.0 * t**5)
    return position, velocity, acceleration / 2.0, c3, c4, c5


def evaluate_quintic(coefficients: tuple[float, float, float, float, float, float],
                     t_s: float) -> tuple[float, float, float]:
    """Position, velocity and acceleration of one axis's quintic at ``t_s``."""
    c0, c1, c2, c3, c4, c5 = coefficients
    p = c0 + t_s * (c1 + t_s * (c2 + t_s * (c3 + t_s * (c4 + t_s * c5))))
    v = c1 + t_s * (2 * c2 + t_s * (3 * c3 + t_s * (4 * c4 + t_s * 5 * c5)))
    a = 2 * c2 + t_s * (6 * c3 + t_s * (12 * c4 + t_s * 20 * c5))
    return p, v, a


class MinJerkTracker:
    """One hand's smooth motion: position, velocity and acceleration advanced step by step.

    ``min_horizon_s`` floors the planning horizon so that once a segment's time
    is up the point still follows its goal smoothly instead of snapping to it.

    The quintics are solved per axis on plain floats: the same operations in the same
    order as on (3,) arrays, so the same numbers, at a fraction of numpy's per-call cost
    (the synthetic receiver steps two hands at the mocap rate, in a process that shares
    two cores with the whole cell).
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
        horizon_s = float(max(remaining_s, self._min_horizon_s))
        t_s = min(float(dt_s), horizon_s)
        axes = [evaluate_quintic(quintic_to_rest(p, v, a, g, horizon_s), t_s) for p, v, a, g in zip(
            self.position.tolist(), self.velocity.tolist(), self.acceleration.tolist(), np.asarray(goal).tolist())]
        position, velocity, acceleration = zip(*axes)
        self.position, self.velocity, self.acceleration = np.array(position), np.array(velocity), np.array(acceleration)
        return self.position.copy()
