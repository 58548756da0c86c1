"""The synthetic person's clock on the robot's states."""

import pytest

from shared.contract import HandPair, ObjectPose, RobotState
from shared.mocap.clock import RobotClock


def _state(sim_time_s: float | None, stamp_s: float) -> RobotState:
    return RobotState(q=[0.0] * 14, hands=HandPair(left=[0.4, 0.2, 1.0], right=[0.4, -0.2, 1.0]), gripper=[0.0, 0.0],
                      object=ObjectPose(position=[0.4, 0.0, 1.0], quat_wxyz=[1, 0, 0, 0]), sim_time_s=sim_time_s,
                      stamp=stamp_s)


def test_simulated_time_not_the_stamp_and_the_stamp_of_real_arms() -> None:
    clock = RobotClock()
    assert clock.time_of(_state(0.5, 1000.0)) == 0.5
    assert clock.time_of(_state(0.6, 1000.4)) == 0.6  # 0.1 s simulated in 0.4 s of wall time
    assert RobotClock().time_of(_state(None, 1000.4)) == 1000.4


def test_a_restarted_simulator_continues_the_clock_instead_of_going_back() -> None:
    clock = RobotClock()
    times = [clock.time_of(_state(t, 0.0)) for t in (10.0, 10.01, 0.01, 0.02)]
    assert times == pytest.approx([10.0, 10.01, 10.01, 10.02])
    assert all(b >= a for a, b in zip(times, times[1:]))
