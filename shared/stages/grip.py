"""The grip stage: ``plan/hands`` -> ``plan/grip``, the grip vector restarted from measured hands."""

from __future__ import annotations

from typing import Any

from shared.config import section
from shared.contract import GripPlan, HandoverStart, HandsPlan, Message, RobotState
from shared.grip import GripConfig
from shared.grip.step import GripStep
from shared.stages.base import Stage


class GripStage(Stage):
    """Restarts the grip vector from the first ``robot/state`` and the first after each
    handover start; plans before that produce nothing."""

    INPUTS = (HandsPlan, RobotState)
    OUTPUT = GripPlan

    def __init__(self, step: GripStep) -> None:
        super().__init__()
        self.step = step
        self._reset_seq: int | None = None
        self._needs_reset = True

    def restart(self, start: HandoverStart) -> None:
        self._needs_reset = True

    def receive(self, message: Message) -> GripPlan | None:
        if isinstance(message, RobotState):
            if self._needs_reset:
                self.step.reset(message.hands.left, message.hands.right)
                self._needs_reset, self._reset_seq = False, message.seq
            return None
        if not isinstance(message, HandsPlan):
            return None
        if self._needs_reset:
            self.count("waiting_for_state")
            return None
        result = self.step.step(message.left, message.right)
        return GripPlan(
            left=result.left.tolist(),
            right=result.right.tolist(),
            grip=result.grip.tolist(),
            status=str(result.status),
            phase=message.phase,
            width_error_m=result.width_error_m,
            origin=message.origin,
            inputs=self.named({HandsPlan.TOPIC: message.seq, RobotState.TOPIC: self._reset_seq}),
        )


def grip_stage(tree: dict[str, Any]) -> GripStage:
    """The grip service's stage for the configuration ``tree``."""
    return GripStage(GripStep(section(tree, "grip", GripConfig)))
