"""The planning stage: a new person in front of the robot starts the planner's handover again."""

from __future__ import annotations

import numpy as np

from shared.config import load_config
from shared.contract import HandoverStart, HandoverStartDetail, ReceiverHands, RobotState
from shared.stages.planning import hsmm_stage


def _state() -> RobotState:
    return RobotState(q=[0.0] * 14, hands={"left": [0.29, 0.15, 1.0], "right": [0.29, -0.15, 1.0]}, gripper=[0.0, 0.0],
                      object={"position": [0.29, 0.0, 1.0], "quat_wxyz": [1.0, 0.0, 0.0, 0.0]},
                      held_by_robot=[True, True], held_by_receiver=[False, False])


def _hands(x_m: float, z_m: float, height_m: float, stand: tuple[float, float]) -> ReceiverHands:
    return ReceiverHands(left=[x_m, -0.15, z_m], right=[x_m, 0.15, z_m], height_m=height_m, stand=stand)


def _plans(old_person_frames: int) -> list[list[float]]:
    """The stage's plans for a new person standing still after ``old_person_frames`` frames of
    the previous one, who is still carrying the last object 30 cm nearer and higher."""
    stage = hsmm_stage(load_config())
    changes: list[str] = []
    stage.count = changes.append
    stage.on(HandoverStart(detail=HandoverStartDetail(index=1, object="book", grip_width_m=0.24, shape="box",
                                                      depth_m=0.17, width_m=0.24, height_m=0.04)))
    stage.on(_state())
    for _ in range(old_person_frames):
        stage.on(_hands(0.55, 1.1, 1.6, (0.9, 0.0)))
    plans = [stage.on(_hands(0.85, 0.8, 1.8, (0.95, 0.02))) for _ in range(30)]
    assert changes.count("receiver_changed") == (1 if old_person_frames else 0)
    return [plan.left + plan.right for plan in plans if plan is not None]


def test_the_previous_persons_last_frames_leave_no_trace_in_the_plan() -> None:
    fresh, after_old = _plans(0), _plans(3)
    assert len(fresh) == len(after_old) == 30
    np.testing.assert_array_equal(np.array(after_old), np.array(fresh))
