"""One handover, from the robot holding the object to the receiver walking off with it.

The simulated cell owns the episode: it decides when a handover has
succeeded (the robot let go, the receiver holds with both hands and has taken
the object clear of the robot's hands), failed (the object dropped) or timed
out, and then starts the next one. The monitor is pure so that offline tests
and the service judge handovers by the same rule. (The gate every service
screens its inputs with is ``shared.episode``: it needs no simulator.)
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from shared.errors import ConfigError
from shared.objects import STUDY_OBJECTS
from shared.sim.state import SimState


class Outcome(enum.StrEnum):
    SUCCEEDED = "succeeded"
    DROPPED = "dropped"
    TIMED_OUT = "timed_out"


@dataclass(frozen=True)
class EpisodeConfig:
    """The rule that ends a handover, and which objects the cell cycles through."""

    objects: tuple[str, ...] = STUDY_OBJECTS
    timeout_s: float = 40.0
    clear_distance_m: float = 0.2

    def __post_init__(self) -> None:
        if not self.objects:
            raise ConfigError("episode.objects must name at least one object")
        if not (math.isfinite(self.timeout_s) and self.timeout_s > 0):
            raise ConfigError(f"episode.timeout_s={self.timeout_s} must be > 0")
        if not self.clear_distance_m > 0:
            raise ConfigError(f"episode.clear_distance_m={self.clear_distance_m} must be > 0")


@dataclass(frozen=True)
class EpisodeReport:
    """What ``event/handover_end`` says about one handover."""

    index: int
    object_name: str
    outcome: Outcome
    duration_s: float
    robot_hold_width_error_max_m: float
    robot_hold_width_error_mean_m: float
    hand_speed_max_mps: float
    released_at_s: float | None
    receiver_contact_width_error_max_m: float = 0.0

    def detail(self) -> dict[str, float | int | bool | str]:
        detail: dict[str, float | int | bool | str] = {
            "index": self.index,
            "object": self.object_name,
            "outcome": str(self.outcome),
            "succeeded": self.outcome is Outcome.SUCCEEDED,
            "dropped": self.outcome is Outcome.DROPPED,
            "duration_s": round(self.duration_s, 4),
            "robot_hold_width_error_max_m": self.robot_hold_width_error_max_m,
            "robot_hold_width_error_mean_m": self.robot_hold_width_error_mean_m,
            "hand_speed_max_mps": round(self.hand_speed_max_mps, 4),
            "receiver_contact_width_error_max_m": self.receiver_contact_width_error_max_m,
        }
        if self.released_at_s is not None:
            detail["released_at_s"] = round(self.released_at_s, 4)
        return detail


class EpisodeMonitor:
    """Watches simulator states of one handover and says when and how it ended.

    It also measures the grip width error while the robot alone holds the
    object (both grippers, no receiver hand on it): the quantity the grip QP exists for.
    Once a receiver palm touches the object, the person's push shares in that width (a
    palm arriving at the near face squeezed a held book by up to 4 mm while the robot's
    commands kept it to 0.03 mm), so that stretch is measured apart, until the receiver
    holds it with both hands;
    and the robot hands' peak speed while they hold it, to set beside the human
    givers' (how human-like the motion is, not only whether it works).
    """

    def __init__(self, config: EpisodeConfig, *, index: int, object_name: str, start: SimState) -> None:
        self.config = config
        self.index = index
        self.object_name = object_name
        self._start_s = start.time_s
        self._initial_width_m = start.grip_width_m
        self._width_errors_m: list[float] = []
        self._contact_width_error_max_m = 0.0
        self._released_at_s: float | None = None
        self._last = start
        self._hand_speed_max_mps = 0.0

    def update(self, state: SimState) -> EpisodeReport | None:
        """The report once the handover has ended, else None."""
        elapsed_s = state.time_s - self._start_s
        if all(state.object_held_by_robot) and not any(state.object_held_by_receiver):
            error_m = abs(state.grip_width_m - self._initial_width_m)
            if state.receiver_touches:
                self._contact_width_error_max_m = max(self._contact_width_error_max_m, error_m)
            else:
                self._width_errors_m.append(error_m)
        if state.robot_holds and state.time_s > self._last.time_s:
            dt_s = state.time_s - self._last.time_s
            speed_mps = max(float(np.linalg.norm(state.hands[s] - self._last.hands[s])) / dt_s for s in state.hands)
            self._hand_speed_max_mps = max(self._hand_speed_max_mps, speed_mps)
        self._last = state
        if self._released_at_s is None and not state.robot_holds:
            self._released_at_s = elapsed_s
        if state.object_dropped:
            return self._report(Outcome.DROPPED, elapsed_s)
        if state.receiver_holds and not state.robot_holds and self._clear_of_robot(state):
            return self._report(Outcome.SUCCEEDED, elapsed_s)
        if elapsed_s > self.config.timeout_s:
            return self._report(Outcome.TIMED_OUT, elapsed_s)
        return None

    def _clear_of_robot(self, state: SimState) -> bool:
        return all(
            np.linalg.norm(state.object_pos_m - hand) > self.config.clear_distance_m
            for hand in state.hands.values()
        )

    def _report(self, outcome: Outcome, elapsed_s: float) -> EpisodeReport:
        errors_m = self._width_errors_m or [0.0]
        return EpisodeReport(
            self.index,
            self.object_name,
            outcome,
            elapsed_s,
            robot_hold_width_error_max_m=max(errors_m),
            robot_hold_width_error_mean_m=sum(errors_m) / len(errors_m),
            hand_speed_max_mps=self._hand_speed_max_mps,
            released_at_s=self._released_at_s,
            receiver_contact_width_error_max_m=self._contact_width_error_max_m,
        )
