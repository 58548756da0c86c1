"""The real cell's handovers: arm (go to the holding posture, close the hands), hand over, repeat.

In the simulated cell the simulator resets the object into the robot's hands. Real
arms must get there: before each handover the driver itself drives both arms to the
holding posture for the object (through the same safe stream as any command) and
closes the hands; once the arms are there and both hands report holding, the
handover starts and the bus's ``robot/command`` is followed. The handover is judged
by the simulated cell's rule (``EpisodeMonitor``) on the observed state; then the next
object is armed. Pure: the service supplies the postures and the observed states.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from shared.sim.episode import EpisodeConfig, EpisodeMonitor, EpisodeReport
from shared.objects import HandoverObject, get_object
from shared.sim.state import SimState


class CellPhase(enum.StrEnum):
    ARMING = "arming"
    HANDING = "handing"


@dataclass(frozen=True)
class Started:
    """A handover began: ``index`` of ``obj``."""

    index: int
    obj: HandoverObject


class CellEpisodes:
    """Which phase the cell is in and what the arms should do while arming."""

    def __init__(self, config: EpisodeConfig, objects: Iterator[str],
                 holding_q: Callable[[HandoverObject], np.ndarray], *, tolerance_rad: float) -> None:
        self.config = config
        self._objects = objects
        self._holding_q = holding_q
        self.tolerance_rad = tolerance_rad
        self.index = -1
        self._monitor: EpisodeMonitor | None = None
        self._arm(next(self._objects))

    def _arm(self, name: str) -> None:
        self.phase = CellPhase.ARMING
        self.obj = get_object(name)
        self.target_q = np.asarray(self._holding_q(self.obj), dtype=float)
        self._monitor = None

    def update(self, state: SimState) -> Started | EpisodeReport | None:
        """Advance on an observed state; returns what happened (start or end), if anything."""
        if self.phase is CellPhase.ARMING:
            there = float(np.max(np.abs(state.q - self.target_q))) <= self.tolerance_rad
            if there and all(state.object_held_by_robot):
                self.index += 1
                self.phase = CellPhase.HANDING
                self._monitor = EpisodeMonitor(self.config, index=self.index, object_name=self.obj.name, start=state)
                return Started(self.index, self.obj)
            return None
        assert self._monitor is not None
        report = self._monitor.update(state)
        if report is not None:
            self._arm(next(self._objects))
        return report
