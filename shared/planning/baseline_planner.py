"""The paper's comparison planner: hands straight toward the receiver's hands."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shared.learning.baseline import StraightLineController
from shared.planning.base import IntegratingPlanner
from shared.planning.limits import PlanLimits

STALL_FRACTION = 0.1
"""The baseline's hands count as met when they close in on the receiver's hands slower
than this fraction of its speed limit (both are then holding the object, or stuck)."""


class BaselinePlanner(IntegratingPlanner):
    """Straight toward the receiver's hands (robot left -> receiver right). Phase is reach
    until both hands are at the standoff or no longer closing in on the receiver's hands
    (the hands meet on an object too deep for the standoff), then transfer. Once the robot
    has let go (``PlannerInput.robot_holds`` False) the hands go straight back to where they
    started after the last reset, phase retreat: chasing the receiver's hands after the
    handover would only get in the person's way."""

    def __init__(self, rate_hz: float, speed_limit_mps: float = 0.5, standoff_m: float = 0.15, *,
                 limits: PlanLimits = PlanLimits()) -> None:
        self.controller = StraightLineController(speed_limit_mps, standoff_m)
        self._home_controller = StraightLineController(speed_limit_mps, 0.0)
        super().__init__(rate_hz, np.array([1.0, 0.0, 0.0]), limits)

    def reset(self, limits: PlanLimits | None = None) -> None:
        super().reset(limits)
        self._home: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self._last_gaps_m: NDArray[np.float64] | None = None

    def _velocities(self, rl, rr, left, right, obj, obs):  # type: ignore[no-untyped-def]
        if self._home is None:
            self._home = (left.copy(), right.copy())
        dt_s = 1.0 / self.rate_hz
        if not obs.robot_holds:
            v_left = (self._home_controller.next_position(left, self._home[0], dt_s) - left) / dt_s
            v_right = (self._home_controller.next_position(right, self._home[1], dt_s) - right) / dt_s
            return v_left, v_right, np.array([0.0, 0.0, 1.0])
        v_left = (self.controller.next_position(left, rr, dt_s) - left) / dt_s
        v_right = (self.controller.next_position(right, rl, dt_s) - right) / dt_s
        gaps_m = np.array([np.linalg.norm(rr - left), np.linalg.norm(rl - right)])
        closing_mps = np.inf if self._last_gaps_m is None else float(np.max(self._last_gaps_m - gaps_m)) / dt_s
        self._last_gaps_m = gaps_m
        arrived = self.controller.arrived(left, rr) and self.controller.arrived(right, rl)
        stalled = closing_mps < STALL_FRACTION * self.controller.speed_limit_mps
        return v_left, v_right, np.array([0.0, 1.0, 0.0]) if arrived or stalled else np.array([1.0, 0.0, 0.0])
