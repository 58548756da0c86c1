"""Simulator state to the ``robot/state`` message."""

from __future__ import annotations

import numpy as np

from shared.contract import HandPair, ObjectPose, RobotState
from shared.contract.messages import GRIPPER_MAX_OPENING_M
from shared.sim import SimState


def state_message(state: SimState) -> RobotState:
    """The contract's view of one simulator snapshot."""
    quat_wxyz = state.object_quat_wxyz / np.linalg.norm(state.object_quat_wxyz)
    return RobotState(
        q=state.q.tolist(),
        hands=HandPair(left=state.hands["left"].tolist(), right=state.hands["right"].tolist()),
        gripper=np.clip(state.gripper, 0.0, GRIPPER_MAX_OPENING_M).tolist(),
        object=ObjectPose(position=state.object_pos_m.tolist(), quat_wxyz=quat_wxyz.tolist()),
        held_by_robot=list(state.object_held_by_robot),
        held_by_receiver=list(state.object_held_by_receiver),
        dropped=bool(state.object_dropped),
    )
