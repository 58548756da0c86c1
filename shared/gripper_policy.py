"""When the robot lets go: open only once the receiver really holds the object.

Strict on purpose (it decides whether an object can fall): the grippers open
when both of the receiver's hands have held the object for ``confirm_s`` and,
if required, the planner believes the handover is past reaching. Once open
they stay open until the next handover starts, so a flickering belief cannot
re-close them on the receiver's hands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.contract import PHASES, GRIPPER_MAX_OPENING_M
from shared.errors import ConfigError


@dataclass(frozen=True)
class GripperConfig:
    """Gripper openings [m] and the release rule."""

    closed_m: float = 0.0
    open_m: float = GRIPPER_MAX_OPENING_M
    confirm_s: float = 0.3
    require_transfer_phase: bool = True

    def __post_init__(self) -> None:
        if not 0.0 <= self.closed_m < self.open_m <= GRIPPER_MAX_OPENING_M:
            raise ConfigError(
                f"gripper: need 0 <= closed_m < open_m <= {GRIPPER_MAX_OPENING_M}, "
                f"got {self.closed_m}, {self.open_m}"
            )
        if not (math.isfinite(self.confirm_s) and self.confirm_s >= 0):
            raise ConfigError(f"gripper.confirm_s={self.confirm_s} must be >= 0")


class GripperPolicy:
    """Decides the gripper command each cycle from what the robot measures."""

    def __init__(self, config: GripperConfig = GripperConfig()) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """A new handover: the robot holds a new object."""
        self._released = False
        self._held_since_s: float | None = None

    @property
    def released(self) -> bool:
        return self._released

    def opening_m(
        self,
        *,
        time_s: float,
        receiver_holds: tuple[bool, bool],
        phase: tuple[float, ...] | None,
    ) -> float:
        """Gripper opening for both hands at ``time_s``."""
        if self._released:
            return self.config.open_m
        if all(receiver_holds):
            self._held_since_s = time_s if self._held_since_s is None else self._held_since_s
        else:
            self._held_since_s = None
        confirmed = self._held_since_s is not None and time_s - self._held_since_s >= self.config.confirm_s
        past_reach = phase is None or max(range(len(PHASES)), key=phase.__getitem__) != 0
        if confirmed and (past_reach or not self.config.require_transfer_phase):
            self._released = True
            return self.config.open_m
        return self.config.closed_m
