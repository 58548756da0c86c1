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
        stance = Stance()
        if frame.height_m is not None:
            stance = Stance(frame.height_m, stance.standing_x_m, stance.lateral_y_m)
        if frame.stand is not None:
            stance = Stance(stance.height_m, frame.stand[0], frame.stand[1])
        return figure_segments(stance, frame.left, frame.right)
