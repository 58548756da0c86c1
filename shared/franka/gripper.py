"""When to move or grasp with a Franka Hand, from the streamed opening targets.

``robot/command`` carries an opening per hand every cycle; the hand takes one
command at a time and each takes a while. So an action is sent only when the target
differs from the last one sent by more than a tolerance and no action is in flight.
A narrower target than the current opening, or a closed one (within the tolerance
of 0) while the hand holds nothing, is a *grasp* (the fingers stop on whatever is
between them and the hand then reports holding it), sent again until it holds; any
other new target is a *move* (opening lets go). Pure: the adapter
says what is in flight and executes the action it gets.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from shared.contract import GRIPPER_MAX_OPENING_M
from shared.franka.config import GripperDriveConfig


class GripAction(enum.StrEnum):
    MOVE = "move"
    GRASP = "grasp"


@dataclass(frozen=True)
class GripperOrder:
    """One hand command: ``action`` to opening ``width_m`` [m]."""

    action: GripAction
    width_m: float


class GripperCommander:
    """Turns opening targets into hand commands; see the module docstring."""

    def __init__(self, config: GripperDriveConfig = GripperDriveConfig()) -> None:
        self.config = config
        self._sent_m: float | None = None
        self._target_m: float | None = None

    def target(self, opening_m: float) -> bool:
        """The newest opening target; False (ignored) when it is not a finite opening."""
        if not (isinstance(opening_m, (int, float)) and math.isfinite(opening_m)):
            return False
        self._target_m = min(max(float(opening_m), 0.0), GRIPPER_MAX_OPENING_M)
        return True

    def forget(self) -> None:
        """After a reconnect: nothing is known to have been sent, no target is kept."""
        self._sent_m = self._target_m = None

    def next_order(self, *, measured_m: float, grasped: bool, busy: bool) -> GripperOrder | None:
        """The command to send now, or None (nothing new, already holding, or the hand is busy)."""
        target = self._target_m
        if busy or target is None:
            return None
        tol = self.config.tolerance_m
        same = self._sent_m is not None and abs(target - self._sent_m) <= tol
        if target < measured_m - tol or (target <= tol and not grasped):
            if same and grasped:
                return None
            self._sent_m = target
            return GripperOrder(GripAction.GRASP, target)
        if same:
            return None
        self._sent_m = target
        return GripperOrder(GripAction.MOVE, target)
