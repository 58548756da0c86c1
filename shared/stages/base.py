"""What every pipeline stage shares: its input and output types, and naming its inputs.

Each output carries ``inputs``: the ``seq`` of every message it was computed
from, by topic. Zenoh orders messages per key only, so the order in which a
service saw ``robot/state`` and its other input differs from the order a
recorder saw them; naming the inputs makes a recording say exactly what each
stage did, which is what lets ``handover check`` rebuild it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import ClassVar

from shared.contract import HandoverStart, Message

EVENT_INPUT = "event/handover_start"
"""``inputs`` key of the handover start a stage last restarted on."""
HOLD_INPUT = "robot/state:hold"
"""``inputs`` key of the measured state the IK captured the held object's grip from."""


class Stage(ABC):
    """One service's logic: ``on(message)`` for each screened input, an output or None.

    ``count`` is called with a counter name for inputs that produce nothing (the
    service passes its node's counters; offline it is a no-op).
    """

    INPUTS: ClassVar[tuple[type[Message], ...]]
    """Message types the stage consumes besides ``HandoverStart``."""
    OUTPUT: ClassVar[type[Message]]

    def __init__(self) -> None:
        self.count: Callable[[str], None] = lambda name: None
        self._episode: dict[str, int] = {}

    def on(self, message: Message) -> Message | None:
        """Consume one input; the output it produces, if any (``origin`` already set)."""
        if isinstance(message, HandoverStart):
            self._episode = {EVENT_INPUT: message.seq}
            self.restart(message)
            return None
        return self.receive(message)

    def named(self, seqs: dict[str, int | None]) -> dict[str, int]:
        """The ``inputs`` field: the handover start plus ``seqs`` (topic -> seq; None left out)."""
        return {**self._episode, **{topic: seq for topic, seq in seqs.items() if seq is not None}}

    @abstractmethod
    def restart(self, start: HandoverStart) -> None:
        """A new handover started."""

    @abstractmethod
    def receive(self, message: Message) -> Message | None:
        """Any other input."""
