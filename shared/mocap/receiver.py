"""A synthetic receiver that reacts to the object: reach, grasp, retreat, repeat.

It is a deterministic step object (state + input -> frame): each call gets the
caller's time and, when known, the object's position, half-width and whether the
robot has released it. Its hands aim at grasp points on the object WHERE IT IS,
with minimum-jerk (bell-shaped speed) motions that re-plan as the object moves,
limited by the reach of its arms (:mod:`shared.mocap.receiver_body`).

Phases: IDLE (rest, then hesitation) -> REACH -> TRANSFER (holds the object
until the robot releases or a timeout) -> RETREAT (carries the object toward
its body) -> IDLE (pause) -> ... until ``max_handovers``. The simulator, not
this class, decides physical attachment.

Holding: when the observation says so (``ObjectObservation.attached``, e.g.
the simulator's contacts), or else once the object moves *with* the hands
(they advance but get no closer to their grasp points, within
``contact_tolerance_m``), the hands have hold of it, wherever on the object
that happened. From then on they keep that
grip (object + the offsets measured at that moment) instead of aiming at the
nominal grasp points: a hand attached to the object that kept aiming at
"object + nominal offset" would drag the object with it and chase its own
target toward the robot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.errors import ContractError
from shared.mocap.min_jerk import MinJerkTracker
from shared.mocap.figure import Stance
from shared.mocap.receiver_body import ReceiverBody
from shared.mocap.receiver_params import GraspPoints, ReceiverParams
from shared.mocap.source import MocapFrame, MocapSource, ObjectObservation, Phase
from shared.vectors import row_lengths

MIN_MOTION_S = 0.4  # shortest reach/retreat; faster looks robotic
MIN_CONTINUATION_S = 0.25  # shortest finish of a reach taken over under way (a replayed one)
HAND_LEAD_S = 0.1  # at |handedness| = 1 the dominant hand starts this much earlier
TRANSFER_HORIZON_S = 0.12  # how tightly the hands follow a held object
DRAG_PROGRESS_RATIO = 0.5  # a hand closing less than this fraction of its move toward its grasp point drags the object
MIN_DRAG_STEP_M = 1e-4  # moves shorter than this [m] say nothing about contact


@dataclass(frozen=True)
class ReceiverStatus:
    """What the receiver reports beyond its hands."""

    phase: Phase
    handover_count: int  # handovers that reached TRANSFER
    abandoned_count: int  # reaches given up (timeout, object released before the grasp)
    reachable: bool  # both grasp points within reach (after leaning)
    holding: bool  # hands are on the grasp points in TRANSFER
    lean_rad: float  # forward trunk pitch used for the current targets


def grasp_points(grasp: GraspPoints, scene: ObjectObservation) -> NDArray[np.float64]:
    """(2, 3) where the (left, right) hands take the object that ``scene`` shows [m]."""
    return scene.position + np.array(grasp.offsets_m(scene.half_width_m, scene.half_depth_m, rounded=scene.rounded))


class ReactiveReceiver(MocapSource):
    """The synthetic reactive receiver; see the module docstring for its behaviour."""

    def __init__(self, params: ReceiverParams | None = None) -> None:
        self.params = params or ReceiverParams()
        self.body = ReceiverBody(self.params)
        self._rng = np.random.default_rng(self.params.seed)
        self._hands = (MinJerkTracker(self.body.rest_left), MinJerkTracker(self.body.rest_right))
        self._last_s: float | None = None
        self._phase = Phase.IDLE
        self._phase_start_s = 0.0
        self._reach_at_s: float | None = None  # when the hesitation ends
        self._speed_m_s = self.params.approach_speed_m_s
        self._start_s = np.zeros(2)  # per-hand motion start [s]
        self._end_s = np.zeros(2)  # per-hand motion due time [s]
        self._rest = np.array([self.body.rest_left, self.body.rest_right])  # (2, 3), never changed in place
        self._hold = self._rest  # goal before a hand starts
        self._previous_goal = self._hold.copy()
        self._via_done = self.params.mid_reach_pause_s == 0.0
        self._via_origin = self._hold.copy()  # hand positions when the reach began
        self._carry_offsets = np.zeros((2, 3))
        self._grip_offsets: NDArray[np.float64] | None = None  # hands - object once they hold it
        self._positions = self._hold.copy()  # (2, 3) where the hands are: set as they move
        self._last_positions = self._hold.copy()  # hands and grasp points at the previous step
        self._last_grasp = self._hold.copy()
        self._handovers = 0
        self._abandoned = 0
        self._reachable = True
        self._holding = False
        self._lean_rad = 0.0

    def stance(self) -> Stance:
        """This person's stature and where they stand (for drawing them)."""
        return Stance(self.params.height_m, self.params.standing_distance_m, self.params.lateral_offset_m)

    @property
    def status(self) -> ReceiverStatus:
        """Phase, counters and reach state after the latest step."""
        return ReceiverStatus(
            self._phase, self._handovers, self._abandoned, self._reachable, self._holding, self._lean_rad
        )

    @property
    def phase(self) -> Phase:
        """Current phase (idle / reach / transfer / retreat)."""
        return self._phase

    @property
    def handover_count(self) -> int:
        """Number of handovers that reached the transfer phase."""
        return self._handovers

    def next_frame(self, now_s: float, *, scene: ObjectObservation | None = None) -> MocapFrame:
        """Advance to ``now_s`` [s] reacting to ``scene`` (default object if None); return the hands."""
        if self._last_s is None:
            self._last_s = now_s
            self._phase_start_s = now_s
        if now_s < self._last_s:
            raise ContractError(f"time went backwards: {now_s} < {self._last_s}")
        dt_s = now_s - self._last_s
        self._last_s = now_s
        scene = scene or ObjectObservation(
            position=np.array(self.params.default_object_m), half_width_m=self.params.default_half_width_m
        )
        grasp = grasp_points(self.params.grasp, scene)
        dragging = self._dragging(grasp)
        gripping = dragging if scene.attached is None else scene.attached
        reach_goal = self._reach_goal(grasp)
        self._transition(now_s, scene, grasp, reach_goal, gripping)
        if self._grip_offsets is not None:  # holding: the goal is where the hands hold the object
            reach_goal = self._reach_goal(scene.position + self._grip_offsets)
        goal = self._goal(reach_goal)
        self._stretch_for_moving_goal(goal)
        for k, hand in enumerate(self._hands):
            target = goal[k] if now_s >= self._start_s[k] else self._hold[k]
            hand.step(target, self._end_s[k] - now_s, dt_s)
        left, right = (hand.position for hand in self._hands)
        self._positions = np.array([left, right])
        return MocapFrame(time_s=now_s, left=left, right=right, phase=self._phase, height_m=self.params.height_m)

    def continue_reach(self, now_s: float, hands: NDArray[np.float64], velocities: NDArray[np.float64],
                       scene: ObjectObservation) -> None:
        """Take over a reach already under way: the hands are at ``hands`` (2, 3) [m] moving at
        ``velocities`` (2, 3) [m/s] (e.g. a recorded person's, up to now); from here they finish
        it toward the grasp points on ``scene``'s object without a jump in position or velocity."""
        for hand, position, velocity in zip(self._hands, hands, velocities):
            hand.position, hand.velocity, hand.acceleration = position.astype(float), velocity.astype(float), np.zeros(3)
        self._positions = np.array([hand.position for hand in self._hands])
        self._last_s = now_s
        self._enter(Phase.REACH, now_s)
        self._via_done = True
        self._last_positions = np.array(hands, dtype=float)
        grasp = grasp_points(self.params.grasp, scene)
        self._last_grasp = grasp
        goal = self._reach_goal(grasp)
        self._plan(now_s, goal, self._continuing_duration(goal, velocities))

    def _continuing_duration(self, goal: NDArray[np.float64], velocities: NDArray[np.float64]) -> float:
        """The reach's duration, but along no axis longer than twice the time a hand's speed
        toward its goal would cover the rest of that axis in: a minimum-jerk segment that
        starts that fast and takes longer overshoots the goal (a replayed hand handed over
        5 cm before an object's face went 3 cm into it). At least ``MIN_CONTINUATION_S``, so a
        nearly finished axis does not hurry the others."""
        duration_s = self._reach_duration(goal)
        for hand, target, velocity in zip(self._hands, goal, velocities):
            for gap_m, speed_mps in zip((target - hand.position).tolist(), velocity.tolist()):
                if gap_m * speed_mps > 0:
                    duration_s = min(duration_s, 2.0 * gap_m / speed_mps)
        return max(duration_s, MIN_CONTINUATION_S)

    # -- phase logic -------------------------------------------------------------------------

    def _reach_goal(self, targets: NDArray[np.float64]) -> NDArray[np.float64]:
        """``targets`` (2, 3) brought within the arms' reach (leaning if needed); records reachability."""
        solution = self.body.solve(targets[0], targets[1])
        self._reachable, self._lean_rad = solution.reachable, solution.lean_rad
        return solution.hands

    def _dragging(self, grasp: NDArray[np.float64]) -> bool:
        """True when both hands, near their grasp points, moved toward them since the last
        step but got less than half that much closer: the object moves with the hands, so
        they have hold of it. (A hand that follows a moving object, or drifts with a moving
        via point, does not head for its grasp point while it loses ground.)"""
        positions, last_positions = self._positions, self._last_positions
        before = self._last_grasp - last_positions
        gaps_before = row_lengths(before)
        self._last_positions, self._last_grasp = positions, grasp
        if not (gaps_before <= self.params.contact_tolerance_m).all():
            return False  # (the usual case: a hand away from its grasp point says nothing)
        heading = np.einsum("ij,ij->i", positions - last_positions, before) / np.maximum(gaps_before, 1e-9)
        progress = gaps_before - row_lengths(grasp - positions)
        return bool((heading > MIN_DRAG_STEP_M).all() and (progress < DRAG_PROGRESS_RATIO * heading).all())

    def _transition(
        self, now_s: float, scene: ObjectObservation, grasp: NDArray[np.float64], reach_goal: NDArray[np.float64],
        gripping: bool,
    ) -> None:
        elapsed_s = now_s - self._phase_start_s
        if self._phase is Phase.IDLE:
            self._maybe_start_reach(now_s, scene, reach_goal)
        elif self._phase is Phase.REACH:
            if self._via_done and (self._arrived(grasp) or gripping):
                self._handovers += 1
                self._enter(Phase.TRANSFER, now_s)
                self._plan(now_s, reach_goal, TRANSFER_HORIZON_S)
                if gripping:
                    self._grip(scene)
            elif scene.released or elapsed_s > self.params.reach_timeout_s:
                self._abandoned += 1
                self._start_retreat(now_s, scene)
            elif not self._via_done and now_s >= float(self._end_s.max()) + self.params.mid_reach_pause_s:
                self._via_done = True
                self._plan(now_s, reach_goal, self._reach_duration(reach_goal), lead=True)
        elif self._phase is Phase.TRANSFER:
            if scene.released or elapsed_s >= self.params.hold_timeout_s:
                self._start_retreat(now_s, scene)
            elif gripping and self._grip_offsets is None:
                self._grip(scene)
        elif now_s >= float(self._end_s.max()) + self.params.carry_hold_s:  # RETREAT done: rest, pause
            self._enter(Phase.IDLE, now_s)
            self._plan(now_s, self._rest, self._reach_duration(self._rest))
            self._reach_at_s = None
        held = grasp if self._grip_offsets is None else scene.position + self._grip_offsets
        self._holding = self._phase is Phase.TRANSFER and self._arrived(held)

    def _grip(self, scene: ObjectObservation) -> None:
        """Keep the hands where they are on the object from now on (the new goal is where
        they are, so it does not count as a goal that moved)."""
        self._grip_offsets = self._positions - scene.position
        self._previous_goal = self._positions

    def _maybe_start_reach(self, now_s: float, scene: ObjectObservation, reach_goal: NDArray[np.float64]) -> None:
        attempts = self._handovers + self._abandoned
        pause_s = self.params.pause_between_s if attempts else 0.0
        paused = now_s - self._phase_start_s < pause_s
        limit = self.params.max_handovers
        if scene.released or paused or (limit is not None and attempts >= limit):
            self._reach_at_s = None
            return
        if self._reach_at_s is None:
            jitter = self.params.variability
            self._speed_m_s = self.params.approach_speed_m_s * (1.0 + self._rng.uniform(-jitter, jitter))
            self._reach_at_s = now_s + self.params.hesitation_s * (1.0 + self._rng.uniform(-jitter, jitter))
        if now_s >= self._reach_at_s:
            self._enter(Phase.REACH, now_s)
            self._via_done = self.params.mid_reach_pause_s == 0.0
            self._via_origin = self._positions
            goal = self._goal(reach_goal)
            self._plan(now_s, goal, self._reach_duration(goal), lead=True)

    def _start_retreat(self, now_s: float, scene: ObjectObservation) -> None:
        self._enter(Phase.RETREAT, now_s)
        self._carry_offsets = self._positions - scene.position
        goal = self.body.carry_centre + self._carry_offsets
        self._plan(now_s, goal, self._reach_duration(goal))

    def _enter(self, phase: Phase, now_s: float) -> None:
        self._phase = phase
        self._phase_start_s = now_s
        if phase is not Phase.TRANSFER:
            self._grip_offsets = None

    # -- motion ------------------------------------------------------------------------------

    def _goal(self, reach_goal: NDArray[np.float64]) -> NDArray[np.float64]:
        """Where each hand is heading in the current phase."""
        if self._phase is Phase.REACH and not self._via_done:
            return 0.5 * (self._via_origin + reach_goal)  # the mid-reach via point, where it pauses
        if self._phase in (Phase.REACH, Phase.TRANSFER):
            return reach_goal
        if self._phase is Phase.RETREAT:
            return self.body.carry_centre + self._carry_offsets
        return self._rest

    def _reach_duration(self, goal: NDArray[np.float64]) -> float:
        """Duration at the approach (mean) speed for the farther hand; peak speed is 1.875x that."""
        distance_m = float(row_lengths(goal - self._positions).max())
        return max(MIN_MOTION_S, distance_m / self._speed_m_s)

    def _plan(self, now_s: float, goal: NDArray[np.float64], duration_s: float, *, lead: bool = False) -> None:
        """Start a motion of both hands toward ``goal``; with ``lead`` the dominant hand goes first."""
        delays = np.zeros(2)
        if lead:
            lag_s = abs(self.params.handedness) * HAND_LEAD_S
            delays[0 if self.params.handedness > 0 else 1] = lag_s  # handedness > 0: left lags
        self._hold = self._positions
        self._start_s = now_s + delays
        self._end_s = self._start_s + duration_s
        self._previous_goal = goal.copy()

    def _stretch_for_moving_goal(self, goal: NDArray[np.float64]) -> None:
        """A goal whose distance from the hand grew (shrank) by d metres gets d / speed more
        (less) time, so re-targeting keeps the reach at the person's pace: an object the giver
        brings closer is met sooner, not approached more slowly (which made the loop's
        receivers peak at 0.69 m/s where the data's do at 0.98)."""
        positions = self._positions
        closer_m = row_lengths(self._previous_goal - positions) - row_lengths(goal - positions)
        self._end_s = self._end_s - closer_m / self._speed_m_s
        self._previous_goal = goal.copy()

    def _arrived(self, grasp: NDArray[np.float64]) -> bool:
        return bool((row_lengths(self._positions - grasp) <= self.params.arrival_tolerance_m).all())
