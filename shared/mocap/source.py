"""The one interface every receiver source implements, and the frame it yields.

Replay, the synthetic reactive receiver and the live OptiTrack client are
interchangeable behind :class:`MocapSource`, so the mocap service, offline
evaluation and tests drive any of them with the same loop: the hooks a loop
needs (a handover began, what to add to the stats) are part of the interface,
so no loop asks which source it has.
"""

from __future__ import annotations

import enum
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from types import TracebackType
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.contract import HandoverStart
from shared.errors import ContractError
from shared.vectors import all_finite

if TYPE_CHECKING:
    from shared.mocap.figure import Stance


class Phase(enum.StrEnum):
    """Handover phase of the receiver; values match the contract's phase labels."""

    IDLE = "idle"
    REACH = "reach"
    TRANSFER = "transfer"
    RETREAT = "retreat"


def as_position(value: ArrayLike, *, name: str) -> NDArray[np.float64]:
    """Return a read-only finite (3,) float array, or raise ContractError naming ``name``."""
    try:
        array = np.array(value, dtype=np.float64).reshape(3)
    except (TypeError, ValueError):
        raise ContractError(f"{name} must be 3 numbers [m], got {value!r}") from None
    if not all_finite(array):
        raise ContractError(f"{name} must be finite [m], got {value!r}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class MocapFrame:
    """Receiver hands (and the object when known) at one instant, robot world frame.

    ``time_s`` is on the caller's clock (the ``now_s`` passed to ``next_frame``),
    so every source stamps frames the same way. ``stale`` marks a frame that
    repeats the last good positions because tracking was lost. ``height_m``: the
    person's stature when the source knows it (a synthetic person, a measured one).
    """

    time_s: float
    left: NDArray[np.float64]
    right: NDArray[np.float64]
    object: NDArray[np.float64] | None = None
    phase: Phase | None = None
    stale: bool = False
    height_m: float | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.time_s):
            raise ContractError(f"time_s must be finite, got {self.time_s!r}")
        object.__setattr__(self, "left", as_position(self.left, name="left"))
        object.__setattr__(self, "right", as_position(self.right, name="right"))
        if self.object is not None:
            object.__setattr__(self, "object", as_position(self.object, name="object"))
        if self.phase is not None and not isinstance(self.phase, Phase):
            try:
                object.__setattr__(self, "phase", Phase(self.phase))
            except ValueError:
                valid = ", ".join(p.value for p in Phase)
                raise ContractError(f"phase must be one of {valid}, got {self.phase!r}") from None


@dataclass(frozen=True, eq=False)
class ObjectObservation:
    """What a reactive source may know of the handed-over object at this step.

    ``half_width_m`` is half the object's extent along y (the grip width / 2) and
    ``half_depth_m`` half its extent along x (toward the receiver), so hands can
    aim at its surface instead of into it (``rounded`` for a cylinder or sphere,
    whose near face curves back toward the centre away from its middle);
    ``released`` is True once the robot has
    let go of it. ``attached`` says whether both of the receiver's hands have hold
    of the object, when something knows (a simulator's contacts, a glove's force
    sensors); None leaves the receiver to infer it from how the object moves.
    """

    position: NDArray[np.float64]
    half_width_m: float
    half_depth_m: float = 0.0
    rounded: bool = False
    released: bool = False
    attached: bool | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", as_position(self.position, name="object position"))
        for name in ("half_width_m", "half_depth_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise ContractError(f"{name} must be in [0, 1] m, got {value!r}")


class MocapSource(ABC):
    """A source of receiver frames, polled by the caller at its own rate.

    ``next_frame`` never blocks for long: it returns the frame for ``now_s`` or
    ``None`` when it has nothing (replay finished, no fresh network data).
    Sources that do not react to the object ignore ``scene``.
    """

    @abstractmethod
    def next_frame(
        self, now_s: float, *, scene: ObjectObservation | None = None
    ) -> MocapFrame | None:
        """Return the receiver frame at ``now_s`` [s], or None if there is none."""

    def on_handover_start(self, start: HandoverStart) -> None:
        """A new handover began (``event/handover_start``); sources that keep something per
        handover restart it here. Sources that do not ignore it."""

    def counts(self) -> dict[str, int]:
        """The source's own counters for the service's stats, by full name; none by default."""
        return {}

    def stance(self) -> Stance | None:
        """Who is tracked (stature, where they stand), when the source knows; for drawing."""
        return None

    def close(self) -> None:
        """Release resources (sockets); the default source holds none."""

    def __enter__(self) -> MocapSource:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
