"""The planning stage (hsmm and baseline services): one planner step per mocap frame."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from shared.contract import Event, HandsPlan, Message, ReceiverHands, RobotState
from shared.learning import PlanLimits, Planner, PlannerInput
from shared.stages.base import Stage

LimitsFor = Callable[[dict[str, Any] | None], tuple[PlanLimits, float | None]]
"""From an ``event/handover_start`` detail: the planner's limits and the receiver's contact x."""


class PlanningStage(Stage):
    """``mocap/receiver`` + the newest ``robot/state`` -> ``plan/hands``.

    The planner restarts on every handover start, with limits for the announced
    object; frames before the first state of a handover produce nothing.
    """

    INPUTS = (ReceiverHands, RobotState)
    OUTPUT = HandsPlan

    def __init__(self, controller: str, planner: Planner, limits_for: LimitsFor) -> None:
        super().__init__()
        self.controller = controller
        self.planner = planner
        self._limits_for = limits_for
        self._state: RobotState | None = None
        self._contact_x_m: float | None = None

    def restart(self, event: Event) -> None:
        self.planner.reset()
        self.planner.limits, self._contact_x_m = self._limits_for(event.detail)
        self._state = None

    def receive(self, message: Message) -> HandsPlan | None:
        if isinstance(message, RobotState):
            self._state = message
            return None
        if not isinstance(message, ReceiverHands):
            return None
        state = self._state
        if state is None:
            self.count("waiting_for_state")
            return None
        output = self.planner.step(
            PlannerInput(
                time_s=message.stamp,
                receiver_left=np.array(message.left),
                receiver_right=np.array(message.right),
                robot_left=np.array(state.hands.left),
                robot_right=np.array(state.hands.right),
                object=np.array(state.object.position),
                robot_holds=True if state.held_by_robot is None else any(state.held_by_robot),
                contact_x_m=self._contact_x_m,
            )
        )
        if not (np.all(np.isfinite(output.left)) and np.all(np.isfinite(output.right))):
            self.count("no_prediction")
            return None
        phase = np.clip(output.phase, 0.0, 1.0)
        return HandsPlan(
            left=output.left.tolist(),
            right=output.right.tolist(),
            phase=(phase / phase.sum()).tolist(),
            controller=self.controller,
            origin=message.origin,
            inputs=self.named({ReceiverHands.TOPIC: message.seq, RobotState.TOPIC: state.seq}),
        )
