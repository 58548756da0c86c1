"""The planning stage (hsmm and baseline services): one planner step per mocap frame."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from shared.config import REPO_ROOT, section
from shared.errors import ConfigError
from shared.contract import HandoverStart, HandsPlan, Message, ReceiverHands, RobotState
from shared.planning import Planner, PlannerInput, PlanningConfig, handover_limits
from shared.stages.base import Stage
from shared.vectors import all_finite


@dataclass(frozen=True)
class HsmmServiceConfig:
    """Which trained model the hsmm service runs (relative paths are from the repository root)."""

    model: str = "models/hsmm/default.npz"
    max_speed_mps: float = 1.2
    transfer_coupling_s: float | None = 0.15
    giver_height_m: float | None = None
    """The stature [m] of the giver the robot stands in for, which sets the meeting height;
    None: the model's training givers' (``TrainedModel.meeting_height``)."""

    def __post_init__(self) -> None:
        if self.giver_height_m is not None and not 1.0 <= self.giver_height_m <= 2.3:
            raise ConfigError(f"hsmm.giver_height_m must be in [1.0, 2.3] m or null, got {self.giver_height_m!r}")


@dataclass(frozen=True)
class BaselineServiceConfig:
    """The baseline service's speed limit and how far short of the receiver's hands it stops."""

    speed_limit_mps: float = 0.5
    standoff_m: float = 0.15


class PlanningStage(Stage):
    """``mocap/receiver`` + the newest ``robot/state`` -> ``plan/hands``.

    The planner restarts on every handover start, with the limits the library builds
    for the announced object; frames before the first state of a handover produce nothing.

    A receiver whose stance (``height_m``, ``stand``) changes is another person (the varied
    synthetic receivers change at a handover start, and the previous one's last frames can
    arrive after the restart): the planner starts the handover again, so the step from one
    person's hands to the next is not read as a reach (``receiver_changed`` counts it).

    Both planners may run in one cell: a handover start that names a ``controller``
    lets only that planner publish for the handover (the other keeps stepping, so
    either can take the next one, and counts ``standby``); without the field every
    running planner publishes.
    """

    INPUTS = (ReceiverHands, RobotState)
    OUTPUT = HandsPlan

    def __init__(self, controller: str, planner: Planner, config: PlanningConfig,
                 giver_height_m: float | None = None) -> None:
        super().__init__()
        self.controller = controller
        self._giver_height_m = giver_height_m
        self.planner = planner
        self._config = config
        self._base_limits = planner.limits
        self._state: RobotState | None = None
        self._contact_x_m: float | None = None
        self._person: tuple[object, object] | None = None
        self._active = True

    def restart(self, start: HandoverStart) -> None:
        limits, self._contact_x_m = handover_limits(self._base_limits, start, self._config)
        self.planner.reset(limits)
        self._state = None
        self._active = start.detail.controller in (None, self.controller)

    def receive(self, message: Message) -> HandsPlan | None:
        if isinstance(message, RobotState):
            self._state = message
            return None
        if not isinstance(message, ReceiverHands):
            return None
        person = message.person
        if self._person is not None and person != self._person:
            self.planner.reset(self.planner.limits)
            self.count("receiver_changed")
        self._person = person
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
                receiver_height_m=message.height_m,
                giver_height_m=self._giver_height_m,
            )
        )
        if not (all_finite(output.left) and all_finite(output.right)):
            self.count("no_prediction")
            return None
        if not self._active:
            self.count("standby")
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


def hsmm_stage(tree: dict[str, Any]) -> PlanningStage:
    """The hsmm service's stage for the configuration ``tree``."""
    from shared.learning import load_model
    from shared.planning import HsmmPlanner, plan_limits
    from shared.runtime import ControlConfig

    config = section(tree, "hsmm", HsmmServiceConfig)
    path = Path(config.model)
    model = load_model(path if path.is_absolute() else REPO_ROOT / path)
    rate_hz = section(tree, "control", ControlConfig).rate_hz
    planner = HsmmPlanner(model, rate_hz, config.max_speed_mps, limits=plan_limits(tree),
                          transfer_coupling_s=config.transfer_coupling_s, tcp_hands=True)
    return PlanningStage("hsmm", planner, section(tree, "planning", PlanningConfig), config.giver_height_m)


def baseline_stage(tree: dict[str, Any]) -> PlanningStage:
    """The baseline service's stage for the configuration ``tree``."""
    from shared.planning import BaselinePlanner, plan_limits
    from shared.runtime import ControlConfig

    config = section(tree, "baseline", BaselineServiceConfig)
    rate_hz = section(tree, "control", ControlConfig).rate_hz
    planner = BaselinePlanner(rate_hz, config.speed_limit_mps, config.standoff_m, limits=plan_limits(tree))
    return PlanningStage("baseline", planner, section(tree, "planning", PlanningConfig))
