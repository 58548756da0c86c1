"""The loop of every pipeline service: screened inputs into a stage, its outputs onto the bus."""

from __future__ import annotations

from typing import Any

from shared.contract import HandoverStart
from shared.episode import EpisodeGate
from shared.runtime import service_node
from shared.stages import Stage


def run_stage(service: str, stage: Stage, tree: dict[str, Any]) -> int:
    """Adapt ``stage`` to the bus until stopped (SIGINT/SIGTERM)."""
    gate = EpisodeGate()
    with service_node(service, tree) as node:
        for message_type in stage.INPUTS:
            node.subscribe(message_type)
        node.subscribe(HandoverStart)
        publish = node.publisher(stage.OUTPUT)
        stage.count = node.counters.add
        for message in gate.screen(node.messages(), node.counters):
            output = stage.on(message)
            if output is not None:  # the input it was computed from carries origin and trace on
                publish.put(output, cause=message)
    return 0
