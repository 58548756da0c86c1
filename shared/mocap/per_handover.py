"""The synthetic receiver as a new person at every handover.

A study hands objects to many people; the simulated cell does the same by
drawing the next receiver when ``event/handover_start`` arrives. Which person
comes next is the caller's rule (``params_for(index)``, e.g. seeded and varied).
"""

from __future__ import annotations

from collections.abc import Callable

from shared.contract import HandoverStart
from shared.mocap.figure import Stance
from shared.mocap.receiver import ReactiveReceiver
from shared.mocap.receiver_params import ReceiverParams
from shared.mocap.source import MocapFrame, MocapSource, ObjectObservation


class ReceiverPerHandover(MocapSource):
    """A :class:`ReactiveReceiver` with ``params_for(0)``, replaced by one with
    ``params_for(n)`` at the n-th handover start."""

    def __init__(self, params_for: Callable[[int], ReceiverParams]) -> None:
        self._params_for = params_for
        self._index = 0
        self.receiver = ReactiveReceiver(params_for(self._index))

    def next_frame(self, now_s: float, *, scene: ObjectObservation | None = None) -> MocapFrame | None:
        return self.receiver.next_frame(now_s, scene=scene)

    def on_handover_start(self, start: HandoverStart) -> None:
        self.receiver.close()
        self._index += 1
        self.receiver = ReactiveReceiver(self._params_for(self._index))

    def stance(self) -> Stance:
        return self.receiver.stance()

    def close(self) -> None:
        self.receiver.close()
