"""Replay a recorded demonstration's receiver as a live-looking mocap source.

The demonstration is only read through :class:`DemonstrationLike`, the few
arrays replay needs, so this module does not depend on the dataset loader's
other details. Positions are interpolated linearly for any ``now_s``, so the
caller's rate need not match the recording's 120 Hz; phase labels are held
from the latest recorded sample at or before the replay time.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from shared.errors import ConfigError, DatasetError
from shared.mocap.source import MocapFrame, MocapSource, ObjectObservation, Phase


class DemonstrationLike(Protocol):
    """The part of a demonstration that replay reads (robot world frame, metres)."""

    @property
    def time_s(self) -> NDArray[np.float64]: ...  # (N,) strictly increasing [s]

    @property
    def receiver_left(self) -> NDArray[np.float64]: ...  # (N, 3) [m], NaN where occluded

    @property
    def receiver_right(self) -> NDArray[np.float64]: ...  # (N, 3) [m], NaN where occluded

    @property
    def object(self) -> NDArray[np.float64]: ...  # (N, 3) [m], NaN where occluded

    @property
    def phase(self) -> Sequence[str | int]: ...  # (N,) names or indices 0..2; blank where unlabelled


class EndBehaviour(enum.StrEnum):
    """What replay does past the demonstration's last sample."""

    STOP = "stop"  # next_frame returns None from then on
    LOOP = "loop"  # start over; the wrap period is the duration plus one sample


@dataclass(frozen=True)
class ReplayConfig:
    """How to play a demonstration back: ``speed`` 2.0 plays twice as fast."""

    speed: float = 1.0
    at_end: EndBehaviour = EndBehaviour.STOP

    def __post_init__(self) -> None:
        if not (math.isfinite(self.speed) and 0.01 <= self.speed <= 100.0):
            raise ConfigError(f"replay speed must be in [0.01, 100], got {self.speed!r}")
        try:
            object.__setattr__(self, "at_end", EndBehaviour(self.at_end))
        except ValueError:
            valid = ", ".join(e.value for e in EndBehaviour)
            raise ConfigError(f"at_end must be one of {valid}, got {self.at_end!r}") from None


def _fill_gaps(time_s: NDArray[np.float64], values: NDArray[np.float64], name: str) -> NDArray[np.float64] | None:
    """Interpolate over occluded (NaN) samples per axis; None if a column is all NaN."""
    values = np.asarray(values, dtype=np.float64)
    if values.shape != (time_s.size, 3):
        raise DatasetError(f"{name} must have shape ({time_s.size}, 3), got {values.shape}")
    filled = values.copy()
    for axis in range(3):
        valid = np.isfinite(values[:, axis])
        if not valid.any():
            return None
        filled[:, axis] = np.interp(time_s, time_s[valid], values[valid, axis])
    return filled


def _phase_labels(labels: Sequence[str | int], count: int) -> list[Phase | None]:
    """Map recorded labels to :class:`Phase`; blank or unknown labels become None.

    Labels are names ("reach", ...) or the loader's indices (0 reach, 1 transfer,
    2 retreat), so a loaded :class:`~shared.data.Demonstration` replays as is.
    """
    if len(labels) != count:
        raise DatasetError(f"phase must have {count} labels, got {len(labels)}")
    known = {p.value: p for p in Phase}
    by_index = dict(enumerate((Phase.REACH, Phase.TRANSFER, Phase.RETREAT)))
    return [
        by_index.get(int(label)) if isinstance(label, (int, np.integer)) else known.get(str(label).strip().lower())
        for label in labels
    ]


class DemonstrationReplay(MocapSource):
    """Plays one demonstration's receiver hands (and object) on the caller's clock.

    Replay time starts at the first ``next_frame`` call (or ``start_s`` if given):
    demonstration time = first sample + (now_s - start) * speed.
    """

    def __init__(
        self, demonstration: DemonstrationLike, config: ReplayConfig | None = None, *, start_s: float | None = None
    ) -> None:
        self._config = config or ReplayConfig()
        time_s = np.asarray(demonstration.time_s, dtype=np.float64).reshape(-1)
        if time_s.size < 2 or not np.all(np.isfinite(time_s)) or np.any(np.diff(time_s) <= 0.0):
            raise DatasetError("demonstration time_s must hold >= 2 finite, strictly increasing samples")
        left = _fill_gaps(time_s, demonstration.receiver_left, "receiver_left")
        right = _fill_gaps(time_s, demonstration.receiver_right, "receiver_right")
        if left is None or right is None:
            raise DatasetError("a receiver hand is never tracked in this demonstration")
        self._time_s = time_s
        self._left = left
        self._right = right
        self._object = _fill_gaps(time_s, demonstration.object, "object")
        self._phases = _phase_labels(demonstration.phase, time_s.size)
        self._height_m: float | None = getattr(demonstration, "receiver_height_m", None)
        """The replayed person's stature (the dataset's anthropometrics), when known."""
        self._period_s = float(time_s[-1] - time_s[0] + np.mean(np.diff(time_s)))
        self._start_s = start_s
        self._finished = False

    @property
    def duration_s(self) -> float:
        """Recorded duration from first to last sample [s], at speed 1."""
        return float(self._time_s[-1] - self._time_s[0])

    @property
    def finished(self) -> bool:
        """True once a STOP replay has passed the last sample."""
        return self._finished

    def demo_time_s(self, now_s: float) -> float | None:
        """Demonstration time shown at ``now_s``; None once a STOP replay has ended."""
        if self._start_s is None:
            self._start_s = now_s
        elapsed_s = max(0.0, (now_s - self._start_s) * self._config.speed)
        if self._config.at_end is EndBehaviour.LOOP:
            elapsed_s = math.fmod(elapsed_s, self._period_s)
        elif elapsed_s > self.duration_s:
            self._finished = True
            return None
        return float(self._time_s[0] + min(elapsed_s, self.duration_s))

    def next_frame(self, now_s: float, *, scene: ObjectObservation | None = None) -> MocapFrame | None:
        """Interpolated receiver frame at ``now_s``; ``scene`` is ignored (replay does not react)."""
        t = self.demo_time_s(now_s)
        if t is None:
            return None
        index = int(np.searchsorted(self._time_s, t, side="right")) - 1
        return MocapFrame(
            time_s=now_s,
            left=self._interp(self._left, t),
            right=self._interp(self._right, t),
            object=None if self._object is None else self._interp(self._object, t),
            phase=self._phases[max(index, 0)],
            height_m=self._height_m,
        )

    def _interp(self, values: NDArray[np.float64], t: float) -> NDArray[np.float64]:
        return np.array([np.interp(t, self._time_s, values[:, axis]) for axis in range(3)])
