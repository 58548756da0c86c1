"""The loop of every pipeline service: screened inputs into a stage, its outputs onto the bus."""

from __future__ import annotations

from typing import Any

from shared.bus.watchdog import InputWatchdog, SafetyConfig
from shared.config import section
from shared.contract import HandoverStart, ReceiverHands, RobotState
from shared.episode import EpisodeGate
from shared.runtime import service_node
from shared.stages import Stage


SENSED = (ReceiverHands, RobotState)
"""Inputs measured from the world; the watchdog says when one went silent."""


def run_stage(service: str, stage: Stage, tree: dict[str, Any]) -> int:
    """Adapt ``stage`` to the bus until stopped (SIGINT/SIGTERM).

    While ``robot/state`` is silent longer than ``safety.input_stale_s`` the stage acts
    on nothing (``held_stale_state``): no plan, no command, the arms keep the last one;
    ``event/input_stale`` / ``event/input_resumed`` say which input and when."""
    gate = EpisodeGate()
    with service_node(service, tree) as node:
        for message_type in stage.INPUTS:
            node.subscribe(message_type)
        node.subscribe(HandoverStart)
        publish = node.publisher(stage.OUTPUT)
        stage.count = node.counters.add
        watched = tuple(t for t in stage.INPUTS if t in SENSED)
        watchdog = InputWatchdog(node, watched, section(tree, "safety", SafetyConfig))
        for message in gate.screen(node.messages(), node.counters):
            if watchdog.stale(RobotState) and not isinstance(message, (RobotState, HandoverStart)):
                node.counters.add("held_stale_state")  # the robot's whereabouts are unknown
                continue
            output = stage.on(message)
            if output is not None:  # the input it was computed from carries origin and trace on
                publish.put(output, cause=message)
    return 0
