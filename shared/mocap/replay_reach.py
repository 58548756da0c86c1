"""A recorded person reaches for the robot's object; the synthetic receiver takes hold.

Replaying a demonstration's receiver against the robot measures the robot against a real
person's reach, but a recording cannot grasp: its hands go where the human giver's object
was, not where the robot's is. So the take plays until its hands come within
``handoff_distance_m`` of their grasp points on the robot's object, or ``FACE_HANDOFF_M`` of
the plane where a palm would touch the object's near face (people take an object by its sides, a quarter of
its depth in front of its centre, where the simulated object has its volume: replayed
palms there pushed it, and the robot holding it, 4-5 cm back and up), or the take's own
transfer begins, or it ends; from there a :class:`ReactiveReceiver` continues the same
reach from the same positions and velocities and takes hold physically. Every handover
replays the take from its start, aligned with ``event/handover_start``.

Between handovers (before the first, and once the synthetic receiver is back at rest) the
person waits where the take starts, so the hands do not jump when a handover begins: a
planner that resets at the start would otherwise see the jump as a burst of receiver
speed, and a learnt one takes it for a reach already under way.
"""

from __future__ import annotations

import numpy as np

from shared.contract import HandoverStart
from shared.mocap.receiver import ReactiveReceiver, grasp_points
from shared.mocap.receiver_body import REST_HEIGHT_RATIO
from shared.mocap.receiver_params import ReceiverParams
from shared.mocap.replay import DemonstrationLike, DemonstrationReplay
from shared.mocap.source import MocapFrame, MocapSource, ObjectObservation, Phase
from shared.receiver_palm import PALM_HALF_LENGTH_M

HANDOFF_DISTANCE_M = 0.05
"""Replayed hands this close to their grasp points hand over to the synthetic receiver."""
FACE_HANDOFF_M = 0.1
"""A replayed palm this far from touching the object's near face hands over too: far enough
for the synthetic receiver to slow from the recorded speed (up to ~1 m/s) and stop at the
face without going into it."""
REST_BEHIND_SHOULDERS_M = 0.08
"""How far in front of the shoulder line the synthetic body rests its hands (receiver_body)."""


def receiver_like(demonstration: DemonstrationLike, **fixed: object) -> ReceiverParams:
    """A synthetic receiver built like the recorded one: standing where its hands start
    (resting in front of the shoulders) and as tall as measured (the dataset's
    anthropometrics, else as their resting height implies), so the body that finishes the
    reach has the recorded person's reach."""
    left, right = (np.nanmedian(np.asarray(hand, dtype=float)[:12], axis=0)
                   for hand in (demonstration.receiver_left, demonstration.receiver_right))
    centre = 0.5 * (left + right)
    measured_m = getattr(demonstration, "receiver_height_m", None)
    height_m = float(np.clip(measured_m if measured_m else centre[2] / REST_HEIGHT_RATIO, 1.3, 2.2))
    return ReceiverParams(**{"height_m": height_m, "arm_span_m": height_m,
                             "standing_distance_m": float(np.clip(centre[0] + REST_BEHIND_SHOULDERS_M, 0.5, 2.0)),
                             "lateral_offset_m": float(np.clip(centre[1], -0.5, 0.5)), **fixed})


class ReplayThenReceiver(MocapSource):
    """The demonstration's receiver until contact, then a reactive receiver (module docstring)."""

    def __init__(self, demonstration: DemonstrationLike, params: ReceiverParams, *,
                 handoff_distance_m: float = HANDOFF_DISTANCE_M) -> None:
        self._demonstration = demonstration
        self._params = params
        self._handoff_distance_m = handoff_distance_m
        self.handoffs = 0
        first = DemonstrationReplay(demonstration).next_frame(0.0)
        assert first is not None  # a fresh replay always has its first sample
        self._start_hands = (first.left, first.right)
        self._restart()
        self._waiting = True

    def _restart(self) -> None:
        self._replay = DemonstrationReplay(self._demonstration)
        self._receiver: ReactiveReceiver | None = None
        self._last: MocapFrame | None = None
        self._waiting = False

    @property
    def replaying(self) -> bool:
        """True while the recorded person's hands are shown (reaching or waiting at the take's
        start), False once the receiver took over."""
        return self._receiver is None

    def on_handover_start(self, start: HandoverStart) -> None:
        self._restart()

    def _waiting_frame(self, now_s: float) -> MocapFrame:
        """The take's first hands, held: the person stands ready for the next handover."""
        left, right = self._start_hands
        return MocapFrame(time_s=now_s, left=left, right=right, phase=Phase.IDLE, height_m=self._params.height_m)

    def counts(self) -> dict[str, int]:
        return {"receiver_handoffs": self.handoffs}

    def next_frame(self, now_s: float, *, scene: ObjectObservation | None = None) -> MocapFrame | None:
        if self._receiver is not None and self._receiver.phase is Phase.IDLE:
            self._receiver, self._waiting = None, True  # back at rest after its handover
        if self._waiting:
            return self._waiting_frame(now_s)
        if self._receiver is None:
            frame = self._replay.next_frame(now_s)
            if frame is not None and not self._should_hand_off(frame, scene):
                self._last = frame
                return MocapFrame(time_s=now_s, left=frame.left, right=frame.right, phase=frame.phase,
                                  height_m=self._params.height_m)
            if self._last is None or scene is None:
                return self._last
            self._hand_off(now_s, self._last, frame, scene)
        return self._receiver.next_frame(now_s, scene=scene)

    def _should_hand_off(self, frame: MocapFrame, scene: ObjectObservation | None) -> bool:
        if scene is None:
            return False
        if frame.phase is Phase.TRANSFER:
            return True
        hands = np.stack([frame.left, frame.right])
        gaps = np.linalg.norm(hands - grasp_points(self._params.grasp, scene), axis=1)
        touching_x_m = float(scene.position[0]) + scene.half_depth_m + PALM_HALF_LENGTH_M
        nearest_x_m = float(hands[:, 0].min())
        return float(gaps.max()) <= self._handoff_distance_m or nearest_x_m - touching_x_m <= FACE_HANDOFF_M

    def _hand_off(self, now_s: float, last: MocapFrame, frame: MocapFrame | None, scene: ObjectObservation) -> None:
        """The reactive receiver continues from the replayed hands (velocity from the last two frames)."""
        current = frame if frame is not None else last
        hands = np.stack([current.left, current.right])
        dt_s = current.time_s - last.time_s
        velocities = (hands - np.stack([last.left, last.right])) / dt_s if dt_s > 0 else np.zeros((2, 3))
        self._receiver = ReactiveReceiver(self._params)
        self._receiver.continue_reach(now_s, hands, velocities, scene)
        self.handoffs += 1
