"""The synthetic person's clock when it lives on the robot's: one frame per ``robot/state``.

In a simulated cell the simulator sets the pace. On a machine that cannot keep real time
(2 slow cores, or many cells on one machine) the physics runs slower than the wall clock; a
synthetic receiver that moved by the wall clock would then reach faster than the simulated
robot can move, do most of the travel, and make the robot's pace a measure of the machine.
Timed by the states' simulated time instead, the person and the robot slow down together,
as a simulation's clock (ROS's ``use_sim_time``) makes every node do, and each state yields
one frame, so a planner that steps once per frame steps once per simulated control period.
"""

from __future__ import annotations

from shared.contract import RobotState


class RobotClock:
    """The time of each new state: its ``clock_s`` (simulated time, or the stamp of real
    arms), made monotonic. A simulator that restarts begins again at 0; the clock then
    goes on from where it was, so the person's motion continues rather than failing on
    time that went backwards."""

    def __init__(self) -> None:
        self._last_raw_s: float | None = None
        self._offset_s = 0.0

    def time_of(self, state: RobotState) -> float:
        raw_s = state.clock_s
        if self._last_raw_s is not None and raw_s < self._last_raw_s:
            self._offset_s += self._last_raw_s - raw_s
        self._last_raw_s = raw_s
        return raw_s + self._offset_s
