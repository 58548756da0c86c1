"""Per-handover tracks of the robot's physical hands, cut from what the monitor saw.

The human-likeness measures (:mod:`shared.learning.likeness`) compare the robot with the
human givers on the robot's *measured* hands: ``robot/state`` between a handover's
``event/handover_start`` and ``event/handover_end`` (by their stamps, on the simulator's
clock, the same clock that stamps the states), with the receiver's hands from
``mocap/receiver`` interpolated at the states' times (and its stature, when the source
sends it). Times are the robot's clock (``RobotState.clock_s``): in a simulated cell the
simulated time, so a simulator slower than real time does not count as a slow robot;
a frame's time there is its stamp carried onto that clock through the states' (stamp,
simulated time) pairs. The giver holds while any gripper
holds the object; the receiver holds once both of its hands do. A track starts where the
handover's receiver appears: the varied synthetic receivers are a new person from the
handover start, and the previous person's last frames (still carrying the last object)
are not this one's reach.
"""

from __future__ import annotations

import numpy as np

from shared.contract import HandoverEnd, HandoverStart, ReceiverHands, RobotState
from shared.learning.likeness import HandoverTrack
from shared.monitoring.monitor import Trace

MIN_SAMPLES = 12
"""A handover with fewer robot states than this (0.1 s at 120 Hz) yields no track."""


def handover_tracks(trace: Trace) -> list[HandoverTrack]:
    """One track per ended handover, in order; a handover seen in fewer than
    ``MIN_SAMPLES`` robot states (or two receiver frames) is left out."""
    starts = sorted(s.message.stamp for s in trace.of(HandoverStart))
    ends = sorted(s.message.stamp for s in trace.of(HandoverEnd))
    states = sorted((s.message for s in trace.of(RobotState)), key=lambda m: m.stamp)
    frames = sorted((s.message for s in trace.of(ReceiverHands)), key=lambda m: m.stamp)
    state_s = np.array([m.stamp for m in states])
    frame_s = np.array([m.stamp for m in frames])
    tracks: list[HandoverTrack] = []
    for end_s in ends:
        start_s = max((s for s in starts if s <= end_s), default=None)
        if start_s is None:
            continue
        window = [frames[i] for i in np.flatnonzero((frame_s >= start_s - 0.5) & (frame_s <= end_s))]
        window = window[_this_persons_frames(window):]
        begin_s = max(start_s, window[0].stamp) if window else start_s
        chosen = [states[i] for i in np.flatnonzero((state_s >= begin_s) & (state_s <= end_s))]
        if len(chosen) >= MIN_SAMPLES and len(window) >= 2:
            tracks.append(_track(chosen, window))
    return tracks


def _this_persons_frames(frames: list[ReceiverHands]) -> int:
    """Index of the first of the trailing frames that show the same person (stature and
    stand) as the last one; 0 when it never changes (or the source knows neither)."""
    if not frames:
        return 0
    person = frames[-1].person
    first = len(frames) - 1
    while first > 0 and frames[first - 1].person == person:
        first -= 1
    return first


def _on_robot_clock(stamp_s: np.ndarray, state_stamp_s: np.ndarray, state_time_s: np.ndarray) -> np.ndarray:
    """Wall-clock stamps carried onto the states' clock: interpolated between the states,
    and beyond the first or last state shifted by its offset (the identity on real arms)."""
    on_clock = np.interp(stamp_s, state_stamp_s, state_time_s)
    for outside, edge in ((stamp_s < state_stamp_s[0], 0), (stamp_s > state_stamp_s[-1], -1)):
        on_clock[outside] = state_time_s[edge] + (stamp_s[outside] - state_stamp_s[edge])
    return on_clock


def _track(states: list[RobotState], frames: list[ReceiverHands]) -> HandoverTrack:
    stamp_s = np.array([m.stamp for m in states])
    time_s = np.array([m.clock_s for m in states])
    frame_s = _on_robot_clock(np.array([m.stamp for m in frames]), stamp_s, time_s)

    def receiver(side: str) -> np.ndarray:
        values = np.array([getattr(f, side) for f in frames])
        return np.stack([np.interp(time_s, frame_s, values[:, axis]) for axis in range(3)], axis=1)

    statures = [f.height_m for f in frames if f.height_m is not None]
    return HandoverTrack.from_samples(
        time_s,
        np.array([m.hands.left for m in states]),
        np.array([m.hands.right for m in states]),
        receiver("left"),
        receiver("right"),
        giver_holds=np.array([m.held_by_robot is None or any(m.held_by_robot) for m in states]),
        receiver_holds=np.array([m.held_by_receiver is not None and all(m.held_by_receiver) for m in states]),
        receiver_height_m=float(np.median(statures)) if statures else None,
    )
