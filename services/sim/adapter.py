"""Simulator state to the ``robot/state`` message."""

from __future__ import annotations

import numpy as np

from shared.contract import HandPair, ObjectPose, RobotState
from shared.contract.messages import GRIPPER_MAX_OPENING_M
from shared.sim import SimState
from shared.vectors import vector_norm


def state_message(state: SimState, sim_time_s: float | None = None) -> RobotState:
    """The contract's view of one snapshot: the simulator's, ``sim_time_s`` into the simulation
    (the cell's clock: it runs on across handovers, whose physics each restart at 0), or the
    observed real arms' (None: their clock is the wall clock)."""
    quat_wxyz = state.object_quat_wxyz / vector_norm(state.object_quat_wxyz)
    return RobotState(
        q=state.q.tolist(),
        hands=HandPair(left=state.hands["left"].tolist(), right=state.hands["right"].tolist()),
        gripper=np.clip(state.gripper, 0.0, GRIPPER_MAX_OPENING_M).tolist(),
        object=ObjectPose(position=state.object_pos_m.tolist(), quat_wxyz=quat_wxyz.tolist()),
        held_by_robot=list(state.object_held_by_robot),
        held_by_receiver=list(state.object_held_by_receiver),
        dropped=bool(state.object_dropped),
        sim_time_s=sim_time_s,
    )
