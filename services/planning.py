"""The loop shared by the hsmm and baseline services: one planner step per mocap frame.

``mocap/receiver`` + ``robot/state`` in, ``plan/hands`` out; the planner
restarts on ``event/handover_start`` with the limits the library builds for the
announced object, and ignores what is still in flight from the previous
handover. The plan carries the mocap frame's ``origin`` so end-to-end latency
can be measured downstream.

Both planners may run in one cell: a ``handover_start`` that names a ``controller``
lets only that planner publish for the handover (the other keeps stepping, so
either can take the next one, and counts ``standby`` plans); without the field
every running planner publishes, as before.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.config import section
from shared.contract import HandoverStart, HandsPlan, ReceiverHands, RobotState
from shared.episode import EpisodeGate
from shared.planning import Planner, PlannerInput, PlanningConfig, handover_limits
from shared.runtime import service_node


def run_planner(service: str, planner: Planner, tree: dict[str, Any]) -> int:
    """Adapt ``planner`` (built with ``plan_limits(tree)``) to the bus until stopped."""
    config = section(tree, "planning", PlanningConfig)
    base_limits = planner.limits
    state: RobotState | None = None
    contact_x_m: float | None = None
    gate = EpisodeGate()
    active = True
    with service_node(service, tree) as node:
        node.subscribe(ReceiverHands)
        node.subscribe(RobotState)
        node.subscribe(HandoverStart)
        publish = node.publisher(HandsPlan)
        for message in gate.screen(node.messages(), node.counters):
            match message:
                case HandoverStart() as start:
                    limits, contact_x_m = handover_limits(base_limits, start, config)
                    planner.reset(limits)
                    active = start.detail.controller in (None, service)
                    state = None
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
                    if not active:
                        node.counters.add("standby")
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
