"""The person the sim's video draws: the newest tracked hands with the stature the source names."""

from __future__ import annotations

from shared.contract import ReceiverHands
from shared.mocap.figure import Segment, Stance, figure_segments


class FigureTracker:
    """Keeps the newest ``mocap/receiver`` frame; nothing is drawn before the first one
    (the hands are parked out of reach until then)."""

    def __init__(self) -> None:
        self._frame: ReceiverHands | None = None

    def update(self, frame: ReceiverHands) -> None:
        self._frame = frame

    def segments(self) -> tuple[Segment, ...]:
        frame = self._frame
        if frame is None:
            return ()
        return figure_segments(Stance.reported(frame.height_m, frame.stand), frame.left, frame.right)
