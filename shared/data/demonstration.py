"""The Demonstration record: one human-to-human handover in the robot world frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.data.columns import PHASE_NAMES

TRAJECTORY_FIELDS = ("giver_left", "giver_right", "receiver_left", "receiver_right", "object")


@dataclass(frozen=True)
class Demonstration:
    """One handover: positions (N, 3) in metres in the robot world frame (z up, x from
    giver toward receiver, origin on the floor under the giver's torso) and the phase per
    frame (0 reach, 1 transfer, 2 retreat). Arrays are read-only."""

    name: str
    giver: str
    receiver: str
    object_name: str
    time_s: NDArray[np.float64]
    giver_left: NDArray[np.float64]
    giver_right: NDArray[np.float64]
    receiver_left: NDArray[np.float64]
    receiver_right: NDArray[np.float64]
    object: NDArray[np.float64]
    phase: NDArray[np.int64]
    rate_hz: float
    giver_height_m: float | None = None
    receiver_height_m: float | None = None
    source: str = ""

    def __post_init__(self) -> None:
        time_s = np.asarray(self.time_s, dtype=float)
        n = time_s.shape[0]
        if time_s.ndim != 1 or n < 2 or np.any(np.diff(time_s) <= 0):
            raise ValueError(f"{self.name}: time_s must be 1-D, increasing, with >= 2 samples")
        object.__setattr__(self, "time_s", _frozen(time_s))
        for field in TRAJECTORY_FIELDS:
            arr = np.asarray(getattr(self, field), dtype=float)
            if arr.shape != (n, 3) or not np.all(np.isfinite(arr)):
                raise ValueError(f"{self.name}: {field} must be finite with shape ({n}, 3), got {arr.shape}")
            object.__setattr__(self, field, _frozen(arr))
        phase = np.asarray(self.phase)
        if phase.shape != (n,) or np.any((phase < 0) | (phase >= len(PHASE_NAMES))):
            raise ValueError(f"{self.name}: phase must be ({n},) with values in 0..{len(PHASE_NAMES) - 1}")
        object.__setattr__(self, "phase", _frozen(phase.astype(np.int64)))
        if not self.rate_hz > 0:
            raise ValueError(f"{self.name}: rate_hz must be positive")

    @property
    def pair(self) -> str:
        """Pair folder name ``Pab_Pcd``; evaluation holds out whole pairs."""
        return f"{self.giver}_{self.receiver}"

    def __len__(self) -> int:
        return int(self.time_s.shape[0])


def _frozen(arr: NDArray) -> NDArray:
    arr = np.array(arr, copy=True)
    arr.setflags(write=False)
    return arr


def resample(demo: Demonstration, rate_hz: float) -> Demonstration:
    """The same handover on a uniform grid at ``rate_hz`` (linear positions, nearest phase).

    Training and evaluation run at the model's rate, not the capture's 120 fps.
    """
    if not rate_hz > 0:
        raise ValueError("rate_hz must be positive")
    t_new = np.arange(0.0, float(demo.time_s[-1]) + 1e-9, 1.0 / rate_hz)
    interp = {
        f: np.stack([np.interp(t_new, demo.time_s, getattr(demo, f)[:, k]) for k in range(3)], axis=1)
        for f in TRAJECTORY_FIELDS
    }
    nearest = np.clip(np.searchsorted(demo.time_s, t_new - 0.5 / demo.rate_hz), 0, len(demo) - 1)
    return Demonstration(
        name=demo.name, giver=demo.giver, receiver=demo.receiver, object_name=demo.object_name,
        time_s=t_new, phase=demo.phase[nearest], rate_hz=rate_hz, giver_height_m=demo.giver_height_m,
        receiver_height_m=demo.receiver_height_m, source=demo.source, **interp,
    )
