"""Bringing the held object to where two people meet: their height for two statures, the
receiver's hands' lateral place.

GMR learns the giver's velocities from one training pair, whose receiver has one stature,
so it lifts the object by that pair's amount whoever the receiver is; a simulated or real
receiver that reaches for the object wherever it is held then takes it at the robot's
height, not at a person's. People meet at a share of their two statures
(``TrainedModel.meeting_height``, learnt from the training givers), so a planner that knows
the receiver's stature (``mocap/receiver``'s ``height_m``) can aim there.

How it gets there keeps the learnt timing: the height gap closes in proportion to the
horizontal gap to the receiver. If the gap to where the hands meet has closed by a share s
of what it was at the handover start, the height has closed the same share of what
remained: the hands move on a straight line in (gap, height), as fast as the gap closes
(GMR's bell-shaped reach and the receiver's approach together), and arrive at the meeting
height when they arrive at the receiver. Progress only ever grows, and the hands count as
met within ``MET_GAP_M``, after which nothing more is added: mocap noise on a gap that
stalls, or the few centimetres the transfer coupling still moves the hands while both hold,
would otherwise be read as the last, steepest share of the climb.

The lateral offset to the meeting point closes by the same share. People meet where both
their hands are: in ``data/demos`` the giver's and the receiver's hand centres are within
a millimetre of each other sideways at mid-transfer, while the giver starts 3 cm (median,
up to 6 cm) to the side of that place. GMR, fed the receiver's hands relative to the
giver's, hardly steers sideways, and the transfer coupling only does once both hold; by
then a replayed person had taken the object 4-5 cm to the side of where their giver
brought it. Offline (held-out pairs) RMSE 0.063 -> 0.062 m, DTW 0.030 -> 0.028 m, arrival
error 0.21 -> 0.18 s; in the loop the replayed P09_P10 laptop take, whose giver moved 6 cm
sideways, went from 1.47-1.49x to 1.37-1.43x its offline RMSE (docs/learning.md).
"""

from __future__ import annotations

import math

MET_GAP_M = 0.03
"""Horizontal gap [m] at which the hands count as met (the height climb is complete); a
handover that starts this close has no reach to share the height over, and the height is
left to the planner's other terms."""


class MeetingHeight:
    """Per handover: the lateral and vertical velocities [m/s] that bring the hands' centre
    to the meeting point's side and to a target height as the horizontal gap to that point
    closes. ``reset`` every handover."""

    def __init__(self, rate_hz: float) -> None:
        if not rate_hz > 0:
            raise ValueError("rate_hz must be positive")
        self.rate_hz = rate_hz
        self.reset()

    def reset(self) -> None:
        self._start_gap_m: float | None = None
        self._progress = 0.0

    @property
    def progress(self) -> float:
        """Share of the starting horizontal gap closed so far (0 at the start, 1 when met)."""
        return self._progress

    def velocities(self, centre: list[float], meeting_point: list[float], height_m: float) -> tuple[float, float]:
        """(y, z) velocities to add this step for hands centred at ``centre`` (x, y, z) that
        meet the receiver at ``meeting_point`` (x, y, ...), aiming at ``height_m``: what
        remains of each gap times the share of the remaining horizontal gap closed since the
        last step, per step."""
        gap_m = max(math.hypot(meeting_point[0] - centre[0], meeting_point[1] - centre[1]) - MET_GAP_M, 0.0)
        if self._start_gap_m is None:
            self._start_gap_m = gap_m
        if self._start_gap_m == 0.0:
            return 0.0, 0.0
        progress = min(1.0, max(self._progress, 1.0 - gap_m / self._start_gap_m))
        if progress <= self._progress:
            return 0.0, 0.0
        per_s = (progress - self._progress) / (1.0 - self._progress) * self.rate_hz
        self._progress = progress
        return (meeting_point[1] - centre[1]) * per_s, (height_m - centre[2]) * per_s
