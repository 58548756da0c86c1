"""The grip stage: ``plan/hands`` -> ``plan/grip``, the grip vector restarted from measured hands."""

from __future__ import annotations

from shared.contract import Event, GripPlan, HandsPlan, Message, RobotState
from shared.grip import GripStep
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

    def restart(self, event: Event) -> None:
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
