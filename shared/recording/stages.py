"""Which stage produced a recorded output, and rebuilding that stage from its configuration.

Each service runs the stage its ``shared.stages`` module builds from the
configuration tree (``hsmm_stage(tree)``, ...; ``shared.stages.registry``), so the check
builds exactly what the service built. The recorded ``inputs`` of an output name the
messages to feed it, in the order the service consumed them: the handover start when it
changed, the state the IK captured the grip from, the newest state, then the stage's own
input.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from shared.contract import GripPlan, HandsPlan, Message, ReceiverHands, RobotCommand
from shared.stages import EVENT_INPUT, HOLD_INPUT


@dataclass(frozen=True)
class StageSpec:
    """One checked stage: the topic it publishes, the topic it steps on, who publishes."""

    output: type[Message]
    primary: type[Message]
    service_of: Callable[[Message], str]

    @property
    def topic(self) -> str:
        return self.output.TOPIC


STAGES: tuple[StageSpec, ...] = (
    StageSpec(HandsPlan, ReceiverHands, lambda plan: plan.controller or "hsmm"),  # type: ignore[attr-defined]
    StageSpec(GripPlan, HandsPlan, lambda plan: "grip"),
    StageSpec(RobotCommand, GripPlan, lambda command: "ik"),
)


def feed_order(inputs: dict[str, int], primary_topic: str, event_changed: bool) -> Iterator[str]:
    """The ``inputs`` keys in the order the service consumed them (see the module doc)."""
    if event_changed and EVENT_INPUT in inputs:
        yield EVENT_INPUT
    others = [key for key in inputs if key not in (EVENT_INPUT, primary_topic)]
    yield from sorted(others, key=lambda key: key != HOLD_INPUT)
    yield primary_topic


def input_topic(key: str) -> str:
    """The topic an ``inputs`` key refers to (a role after ':' is not part of it)."""
    return key.split(":", 1)[0]
