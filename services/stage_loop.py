"""The loop of every pipeline service: screened inputs into a stage, its outputs onto the bus.

One stage per process is how the cell runs by default. ``services.chain`` runs several
stages in one process with the same loop: each output is published as usual and also
handed straight to the stages after it that take it, so it crosses no socket and wakes
no other process.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from shared.bus import Counters, Publisher
from shared.bus.node import handed_over
from shared.bus.watchdog import InputWatchdog, SafetyConfig
from shared.config import section
from shared.contract import HandoverStart, Message, ReceiverHands, RobotState
from shared.episode import EpisodeGate
from shared.errors import ConfigError
from shared.runtime import host_service, service_node
from shared.stages import Stage


SENSED = (ReceiverHands, RobotState)
"""Inputs measured from the world; the watchdog says when one went silent."""


@dataclass(frozen=True)
class _Hosted:
    """One stage in the process, with the service name it counts and publishes under."""

    service: str
    stage: Stage
    publish: Publisher
    counters: Counters

    def takes(self, message: Message) -> bool:
        return isinstance(message, HandoverStart) or isinstance(message, self.stage.INPUTS)


def run_stage(service: str, stage: Stage, tree: dict[str, Any]) -> int:
    """Adapt ``stage`` to the bus until stopped (SIGINT/SIGTERM): the process of one service."""
    return run_stages(service, [(service, stage)], tree)


def check_flow(stages: Sequence[tuple[str, Stage]]) -> None:
    """ConfigError unless each output has one producer and flows only to later stages."""
    producer: dict[type[Message], str] = {}
    for service, stage in stages:
        if stage.OUTPUT in producer:
            raise ConfigError(f"{producer[stage.OUTPUT]} and {service} both publish {stage.OUTPUT.TOPIC}")
        producer[stage.OUTPUT] = service
    for position, (service, stage) in enumerate(stages):
        for later, later_stage in stages[position + 1:]:
            if later_stage.OUTPUT in stage.INPUTS:
                raise ConfigError(f"{service} takes {later_stage.OUTPUT.TOPIC} from {later}: "
                                  f"list the stages in the order data flows ({later} first)")


def run_stages(process: str, stages: Sequence[tuple[str, Stage]], tree: dict[str, Any]) -> int:
    """Adapt ``stages`` (service name, stage; in the order data flows) to the bus in one
    process named ``process``, until stopped (SIGINT/SIGTERM).

    Inputs no stage of the process produces come from the bus; an output goes onto the
    bus and to the later stages that take it. While ``robot/state`` is silent longer than
    ``safety.input_stale_s`` the stages act on nothing (``held_stale_state``): no plan, no
    command, the arms keep the last one; ``event/input_stale`` / ``event/input_resumed``
    say which input and when."""
    check_flow(stages)
    gate = EpisodeGate()
    with service_node(process, tree) as node:
        hosted = []
        for service, stage in stages:
            counters = node.counters if service == process else host_service(node, service, tree)
            stage.count = counters.add
            hosted.append(_Hosted(service, stage, node.publisher(stage.OUTPUT, service=service), counters))
        produced = {stage.OUTPUT for _, stage in stages}
        inputs = list(dict.fromkeys(t for _, stage in stages for t in stage.INPUTS if t not in produced))
        for message_type in inputs:
            node.subscribe(message_type)
        node.subscribe(HandoverStart)
        watched = tuple(t for t in inputs if t in SENSED)
        watchdog = InputWatchdog(node, watched, section(tree, "safety", SafetyConfig))
        for message in gate.screen(node.messages(), node.counters):
            if watchdog.stale(RobotState) and not isinstance(message, (RobotState, HandoverStart)):
                node.counters.add("held_stale_state")  # the robot's whereabouts are unknown
                continue
            arrived = [message]  # data flows forward only (services.chain checks), so one pass
            for stage in hosted:
                for taken in [m for m in arrived if stage.takes(m)]:
                    if stage.counters is not node.counters:
                        stage.counters.add("received")
                    output = stage.stage.on(taken)
                    if output is None:
                        continue
                    published = stage.publish.put(output, cause=taken)  # origin and trace carried on
                    if stage is not hosted[-1]:  # a later stage in this process may take it
                        arrived.append(handed_over(published))
    return 0
