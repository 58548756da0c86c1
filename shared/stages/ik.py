"""The ik stage: ``plan/grip`` + the newest ``robot/state`` -> ``robot/command``, and the release.

The gripper policy's clock is the measured state's ``clock_s`` (when the
receiver's grasp was measured: simulated time in a simulated cell, the stamp on
real arms), not the wall clock at the time of the plan: the release then depends
only on what the stage received, so a recording rebuilds it exactly, and a
simulator behind real time holds the grasp as long in simulated time as it would
in real time.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from shared.config import section
from shared.contract import GripPlan, HandoverStart, Message, RobotCommand, RobotState
from shared.gripper_policy import GripperConfig, GripperPolicy
from shared.kinematics import BimanualIK, IkConfig
from shared.robot import MountConfig
from shared.runtime import ControlConfig
from shared.stages.base import HOLD_INPUT, Stage


class IkStage(Stage):
    """Warm-started from the measured state; captures the held object's grip from the
    first state of a handover in which both grippers hold it (``BimanualIK.hold``)."""

    INPUTS = (GripPlan, RobotState)
    OUTPUT = RobotCommand

    def __init__(self, ik: BimanualIK, gripper: GripperPolicy, period_s: float) -> None:
        super().__init__()
        self.ik = ik
        self.gripper = gripper
        self.period_s = period_s
        self._state: RobotState | None = None
        self._hold_seq: int | None = None

    def restart(self, start: HandoverStart) -> None:
        self.gripper.reset()
        self.ik.reset()
        self._state, self._hold_seq = None, None

    @property
    def _hold_pending(self) -> bool:
        return self._hold_seq is None

    def receive(self, message: Message) -> RobotCommand | None:
        if isinstance(message, RobotState):
            self._state = message
            if self._hold_pending and all(message.held_by_robot or (False,)):
                self.ik.hold(message.q)
                self._hold_seq = message.seq
            return None
        if not isinstance(message, GripPlan):
            return None
        state = self._state
        if state is None:
            self.count("waiting_for_state")
            return None
        opening_m = self.gripper.opening_m(
            time_s=state.clock_s,
            receiver_holds=state.held_by_receiver or (False, False),
            phase=message.phase,
        )
        if self.gripper.released:
            self.ik.release()
        result = self.ik.step(message.left, message.right, message.grip, state.q, self.period_s)
        if not (result.reached_left and result.reached_right):
            self.count("unreached")
        return RobotCommand(
            q=result.q.tolist(),
            gripper=[opening_m, opening_m],
            reached=[result.reached_left, result.reached_right],
            limited=result.limited,
            origin=message.origin,
            inputs=self.named({GripPlan.TOPIC: message.seq, RobotState.TOPIC: state.seq, HOLD_INPUT: self._hold_seq}),
        )


def ik_stage(tree: dict[str, Any]) -> IkStage:
    """The ik service's stage for the configuration ``tree``."""
    mount = section(tree, "robot", MountConfig)
    ik = BimanualIK(dataclasses.replace(section(tree, "ik", IkConfig), mount=mount))
    gripper = GripperPolicy(section(tree, "gripper", GripperConfig))
    return IkStage(ik, gripper, section(tree, "control", ControlConfig).period_s)
