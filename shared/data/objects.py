"""The ten bimanual objects of the dataset, with their real sizes.

``width_m`` is the dimension between the two hands, i.e. the grip width the robot must
keep; ``depth_m`` runs from giver to receiver (each person grasps one half).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Final


@dataclass(frozen=True)
class HandoverObject:
    """An object as named in the dataset's file names, sizes in metres, mass in kg."""

    name: str
    width_m: float
    depth_m: float
    height_m: float
    mass_kg: float

    def __post_init__(self) -> None:
        if not self.name.isalnum():
            raise ValueError(f"object name must be alphanumeric, got {self.name!r}")
        for field in ("width_m", "depth_m", "height_m", "mass_kg"):
            if not getattr(self, field) > 0:
                raise ValueError(f"{field} must be positive for {self.name}")


BIMANUAL_OBJECTS: Final[dict[str, HandoverObject]] = {
    o.name: o
    for o in (
        HandoverObject("pot", 0.153, 0.153, 0.112, 0.60),
        HandoverObject("dishes", 0.250, 0.250, 0.080, 1.61),
        HandoverObject("laptop", 0.342, 0.240, 0.025, 1.36),
        HandoverObject("plush", 0.380, 0.380, 0.150, 0.35),
        HandoverObject("router", 0.200, 0.173, 0.045, 0.38),
        HandoverObject("basketball", 0.240, 0.240, 0.240, 0.60),
        HandoverObject("clothes", 0.420, 0.300, 0.070, 1.04),
        HandoverObject("lbox", 0.400, 0.390, 0.280, 1.16),
        HandoverObject("cardboard", 0.560, 0.355, 0.015, 0.21),
        HandoverObject("bag", 0.460, 0.395, 0.035, 1.30),
    )
}

SINGLE_OBJECTS: Final[dict[str, HandoverObject]] = {
    o.name: o
    for o in (
        HandoverObject("bottle", 0.07, 0.07, 0.25, 0.5),
        HandoverObject("mug", 0.09, 0.09, 0.10, 0.3),
    )
}
"""Stand-ins for the one-handed takes; the loader ignores ``single`` files anyway."""
