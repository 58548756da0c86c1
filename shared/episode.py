"""Which messages belong to the current handover: the gate every service screens its inputs with.

Light on purpose (contract and counters only): grip, ik, mocap and the planners use
it and must not load the simulator. The sim's judge of a handover is
``shared.sim.episode``.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import TYPE_CHECKING

from shared.contract import Event, Message

if TYPE_CHECKING:
    from shared.bus import Counters


class EpisodeGate:
    """Tells messages of the current handover from those still in flight from the last one.

    Zenoh keeps each publisher's messages in order, not messages of different keys:
    a ``robot/state`` published just before ``event/handover_start`` can arrive after
    it. Every message carries ``origin``, the stamp of the measurement it descends
    from (a state's origin is its own stamp), and the event is stamped by the same
    simulator clock, so anything whose origin precedes the event belongs to the
    previous handover.
    """

    def __init__(self) -> None:
        self.started_s = 0.0

    def start(self, event: Message) -> None:
        """A new handover began at the event's stamp."""
        self.started_s = event.stamp

    def admits(self, message: Message) -> bool:
        return message.origin >= self.started_s

    def screen(self, messages: Iterable[Message], counters: Counters) -> Iterator[Message]:
        """A service's inputs, less what is still in flight from the previous handover.

        ``event/handover_start`` passes (and starts the new handover); any other
        message that descends from before it is counted as ``from_previous_handover``
        and dropped. Keep one gate per service: it remembers the start across calls.
        """
        for message in messages:
            if isinstance(message, Event) and message.kind == "handover_start":
                self.start(message)
            elif not self.admits(message):
                counters.add("from_previous_handover")
                continue
            yield message

