"""What the mocap service does with each input, for its own loop or for the simulator's.

The mocap service runs this in a process of its own (``services.mocap``). A simulator can
host it instead (``sim --with-mocap``): the synthetic person is then stepped by the same code
right after each simulated state, and its frame reaches the simulated world without
crossing the bus, while ``mocap/receiver`` is still published for every other service.
"""

from __future__ import annotations

import numpy as np

from services.mocap.sources import MocapConfig
from shared.bus import Counters, Publisher
from shared.contract import HandoverStart, ReceiverHands, RobotState
from shared.mocap import MocapSource, ObjectObservation
from shared.mocap.clock import RobotClock


class MocapFeed:
    """A source, what it sees of the object, and the frames it publishes.

    On the robot's clock (``MocapConfig.on_robot_clock``) one frame per ``robot/state``, at
    the state's time (``on_state`` publishes it); else the caller's loop calls ``emit`` at
    its own rate.
    """

    def __init__(self, source: MocapSource, config: MocapConfig, *, publish: Publisher, counters: Counters) -> None:
        self.source = source
        self._robot_clock = RobotClock() if config.on_robot_clock else None
        self._receiver_height_m = config.receiver_height_m
        self._publish, self._counters = publish, counters
        self._start: HandoverStart | None = None
        self._observation: ObjectObservation | None = None

    @property
    def on_robot_clock(self) -> bool:
        return self._robot_clock is not None

    def on_handover_start(self, start: HandoverStart) -> None:
        """A new handover: its object's size, and (for a varied receiver) a new person."""
        self._start = start
        self.source.on_handover_start(start)

    def on_state(self, state: RobotState) -> ReceiverHands | None:
        """What the source sees of the object from now on; on the robot's clock also the
        frame at the state's time, published and returned (None when there is none)."""
        frame = self.frame_for(state)
        return None if frame is None else self.publish(frame)

    def frame_for(self, state: RobotState) -> ReceiverHands | None:
        """``on_state`` but for the sending: the frame is the caller's to :meth:`publish`.
        A simulator hosting the person computes it before it sends the state and sends it
        right behind, so the planner, which takes both, wakes once for the pair."""
        self._observation = observe_object(state, self._start)
        return None if self._robot_clock is None else self._frame_at(self._robot_clock.time_of(state))

    def emit(self, now_s: float) -> ReceiverHands | None:
        """Step the source to ``now_s`` and publish its frame, or count why there is none."""
        frame = self._frame_at(now_s)
        return None if frame is None else self.publish(frame)

    def publish(self, frame: ReceiverHands) -> ReceiverHands:
        """Send a frame of :meth:`frame_for`; the frame as stamped."""
        return self._publish.put(frame)

    def _frame_at(self, now_s: float) -> ReceiverHands | None:
        """The source stepped to ``now_s``: its frame as a message, or None (counted why)."""
        frame = self.source.next_frame(now_s, scene=self._observation)
        hands = None
        if frame is None or frame.stale:
            self._counters.add("stale_frames" if frame is not None else "no_frame")
        else:
            stance = self.source.stance()
            hands = ReceiverHands(
                left=frame.left.tolist(),
                right=frame.right.tolist(),
                object=None if frame.object is None else frame.object.tolist(),
                phase=None if frame.phase is None else str(frame.phase),
                height_m=frame.height_m if frame.height_m is not None else self._receiver_height_m,
                stand=None if stance is None else [stance.standing_x_m, stance.lateral_y_m],
            )
        for name, value in self.source.counts().items():
            self._counters.set(name, value)
        return hands

    def close(self) -> None:
        self.source.close()


def observe_object(state: RobotState, start: HandoverStart | None) -> ObjectObservation:
    """What the synthetic receiver sees of the object: where it is, its size, who holds it.

    Sizes come from the simulator's ``event/handover_start``; before the first one
    the robot's hand distance stands in for the width.
    """
    if start is None:
        width_m = float(np.linalg.norm(np.subtract(state.hands.left, state.hands.right)))
        depth_m, shape = 0.0, None
    else:
        width_m, depth_m, shape = start.detail.grip_width_m, start.detail.depth_m, start.detail.shape
    held_by_robot, held_by_receiver = state.held_by_robot, state.held_by_receiver
    return ObjectObservation(
        position=state.object.position,
        half_width_m=min(width_m / 2, 1.0),
        half_depth_m=min(depth_m / 2, 1.0),
        rounded=shape in ("cylinder", "sphere"),
        released=held_by_robot is not None and not any(held_by_robot),
        attached=None if held_by_receiver is None else all(held_by_receiver),
    )
