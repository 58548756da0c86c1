"""The loop shared by the hsmm and baseline services: one planner step per mocap frame.

``mocap/receiver`` + ``robot/state`` in, ``plan/hands`` out; the planner
restarts on ``event/handover_start`` and ignores what is still in flight from the
previous handover. The plan carries the mocap frame's
``origin`` so end-to-end latency can be measured downstream.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from shared.config import section
from shared.contract import Event, HandsPlan, ReceiverHands, RobotState
from shared.episode import EpisodeGate
from shared.errors import ConfigError
from shared.learning import PlanLimits, Planner, PlannerInput
from shared.runtime import service_node


@dataclass(frozen=True)
class PlanningConfig:
    """What both planner services bound their plans with (``planning.*``, see PlanLimits).

    ``hand_contact_offset_m``: from a receiver hand's tracked point to the surface it
    touches the object with, along x (the simulated palm proxy's half-length); with the
    object's depth from ``event/handover_start`` it tells the approach limit where
    contact happens.
    """

    plan_lead_m: float = 0.01
    max_accel_mps2: float | None = 4.0
    approach_time_s: float | None = 0.1
    hand_contact_offset_m: float = 0.045

    def __post_init__(self) -> None:
        if not 0.0 <= self.hand_contact_offset_m <= 0.3:
            raise ConfigError(f"planning.hand_contact_offset_m={self.hand_contact_offset_m} must be within [0, 0.3] m")
        try:
            self.limits()
        except ValueError as exc:
            raise ConfigError(f"planning: {exc}") from exc

    def limits(self) -> PlanLimits:
        return PlanLimits(self.plan_lead_m, self.max_accel_mps2, self.approach_time_s)


def _contact_x_m(detail: dict[str, Any] | None, config: PlanningConfig) -> float | None:
    """Where the receiver's hands touch the announced object (None when its depth is not given)."""
    depth_m = (detail or {}).get("depth_m")
    return None if depth_m is None else 0.5 * float(depth_m) + config.hand_contact_offset_m


def run_planner(service: str, planner: Planner, tree: dict[str, Any]) -> int:
    """Adapt ``planner`` to the bus until stopped."""
    config = section(tree, "planning", PlanningConfig)
    state: RobotState | None = None
    contact_x_m: float | None = None
    gate = EpisodeGate()
    with service_node(service, tree) as node:
        node.subscribe(ReceiverHands)
        node.subscribe(RobotState)
        node.subscribe(Event, "handover_start")
        publish = node.publisher(HandsPlan)
        for message in gate.screen(node.messages(), node.counters):
            match message:
                case Event(detail=detail):
                    planner.reset()
                    state, contact_x_m = None, _contact_x_m(detail, config)
                case RobotState() as measured:
                    state = measured
                case ReceiverHands() as frame if state is not None:
                    output = planner.step(
                        PlannerInput(
                            time_s=frame.stamp,
                            receiver_left=np.array(frame.left),
                            receiver_right=np.array(frame.right),
                            robot_left=np.array(state.hands.left),
                            robot_right=np.array(state.hands.right),
                            object=np.array(state.object.position),
                            robot_holds=True if state.held_by_robot is None else any(state.held_by_robot),
                            contact_x_m=contact_x_m,
                        )
                    )
                    if not (np.all(np.isfinite(output.left)) and np.all(np.isfinite(output.right))):
                        node.counters.add("no_prediction")
                        continue
                    phase = np.clip(output.phase, 0.0, 1.0)
                    publish.put(
                        HandsPlan(
                            left=output.left.tolist(),
                            right=output.right.tolist(),
                            phase=(phase / phase.sum()).tolist(),
                            controller=service,
                        ),
                        origin=frame.origin,
                    )
                case ReceiverHands():
                    node.counters.add("waiting_for_state")
    return 0
