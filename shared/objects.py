"""Catalogue of handover objects as rigid proxies with real sizes and masses.

One source of truth for the synthetic demonstrations (shared.data) and the
simulated cell (shared.sim).

The ten objects are those of the human-to-human dataset (Kshirsagar et al. 2023), named
by the dataset's file names; ``book`` and ``stool`` complete the paper's pilot-study set
(folded cloth = the dataset's ``clothes``). Sizes are outer dimensions in the object's
own frame: x points toward the receiver, y joins the two robot hands, z is up.

How the robot holds an object decides ``grip_width_m``, the distance between the two
TCPs along y:

- ``pinch``: the object is thin enough (height <= ``PINCH_MAX_HEIGHT_M``) for the
  Panda fingers to close on its top and bottom faces at its y edges. The TCP (between
  the fingertips) then sits ``PINCH_INSET_M`` inside each edge.
- ``press``: too tall to pinch; the closed fingertips press on the y side faces, so
  the TCP sits ``FINGERTIP_BEYOND_TCP_M`` outside each face.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from shared.errors import ConfigError

# A pinch needs a few mm of clearance below the 80 mm maximum opening to get the
# fingers around the object.
PINCH_MAX_HEIGHT_M = 0.075
# The rubber fingertip pad spans about 18 mm along the approach axis around the TCP;
# the pad's centre on the edge strip leaves this much of the object outside the hand.
PINCH_INSET_M = 0.012
# The fingertip pad ends 9.5 mm past the TCP (0.1129 m vs 0.1034 m from the flange).
FINGERTIP_BEYOND_TCP_M = 0.0095


class Shape(str, Enum):
    """Collision primitive of the proxy; names match MuJoCo geom types."""

    BOX = "box"
    CYLINDER = "cylinder"  # axis along z
    SPHERE = "sphere"


class GraspStyle(str, Enum):
    """How the two Panda hands hold the object (see module docstring)."""

    PINCH = "pinch"
    PRESS = "press"


@dataclass(frozen=True)
class HandoverObject:
    """One object: shape, outer size (x, y, z) in metres, mass in kg, friction.

    For a cylinder size is (diameter, diameter, height); for a sphere all three are the
    diameter, so ``size_m`` is always the bounding box.
    """

    name: str
    description: str
    shape: Shape
    size_m: tuple[float, float, float]
    mass_kg: float
    friction: float = 0.8

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ConfigError(f"object name {self.name!r} must be a plain identifier")
        if len(self.size_m) != 3 or not all(math.isfinite(s) and 0.005 <= s <= 1.0 for s in self.size_m):
            raise ConfigError(f"{self.name}: size_m={self.size_m} needs 3 sizes in [0.005, 1.0] m")
        if self.shape is Shape.CYLINDER and self.size_m[0] != self.size_m[1]:
            raise ConfigError(f"{self.name}: a cylinder needs size_m x == y (diameter), got {self.size_m}")
        if self.shape is Shape.SPHERE and len(set(self.size_m)) != 1:
            raise ConfigError(f"{self.name}: a sphere needs three equal sizes, got {self.size_m}")
        if not (math.isfinite(self.mass_kg) and 0.01 <= self.mass_kg <= 5.0):
            raise ConfigError(f"{self.name}: mass_kg={self.mass_kg} outside [0.01, 5.0] kg")
        if not (math.isfinite(self.friction) and 0.1 <= self.friction <= 2.0):
            raise ConfigError(f"{self.name}: friction={self.friction} outside [0.1, 2.0]")

    @property
    def depth_m(self) -> float:
        """Extent from giver to receiver (x): each person grasps one half."""
        return self.size_m[0]

    @property
    def width_m(self) -> float:
        """Extent between the two hands (y): the width a human giver's hands keep."""
        return self.size_m[1]

    @property
    def height_m(self) -> float:
        return self.size_m[2]

    @property
    def grasp_style(self) -> GraspStyle:
        """Pinch thin objects at their edges, press on the sides of thick ones."""
        return GraspStyle.PINCH if self.size_m[2] <= PINCH_MAX_HEIGHT_M else GraspStyle.PRESS

    @property
    def grip_width_m(self) -> float:
        """Distance between the two robot TCPs (along y) while holding the object."""
        if self.grasp_style is GraspStyle.PINCH:
            return self.size_m[1] - 2.0 * PINCH_INSET_M
        return self.size_m[1] + 2.0 * FINGERTIP_BEYOND_TCP_M

    @property
    def closed_opening_m(self) -> float:
        """Gripper opening once the fingers rest on the object (0 for a press grasp)."""
        return self.size_m[2] if self.grasp_style is GraspStyle.PINCH else 0.0

    @property
    def half_extents_m(self) -> tuple[float, float, float]:
        """Half of ``size_m``: what box geoms and bounds checks use."""
        return (0.5 * self.size_m[0], 0.5 * self.size_m[1], 0.5 * self.size_m[2])


def box(name: str, description: str, x_mm: float, y_mm: float, z_mm: float, mass_kg: float) -> HandoverObject:
    """A box proxy from its (depth, width, height) in millimetres."""
    return HandoverObject(name, description, Shape.BOX, (x_mm / 1e3, y_mm / 1e3, z_mm / 1e3), mass_kg)


def cylinder(name: str, description: str, diameter_mm: float, height_mm: float, mass_kg: float) -> HandoverObject:
    """An upright cylinder proxy from its diameter and height in millimetres."""
    d = diameter_mm / 1e3
    return HandoverObject(name, description, Shape.CYLINDER, (d, d, height_mm / 1e3), mass_kg)


# Box sizes are written (x, y, z) = (depth toward receiver, width between hands, height):
# the dataset lists the long side first, which is the side the hands span.
_CATALOGUE: tuple[HandoverObject, ...] = (
    cylinder("pot", "flowerpot", 153, 112, 0.6),
    cylinder("dishes", "stack of dishes", 250, 80, 1.61),
    box("laptop", "closed laptop", 240, 342, 25, 1.36),
    cylinder("plush", "plush toy", 380, 150, 0.35),
    box("router", "wifi router", 173, 200, 45, 0.38),
    HandoverObject("basketball", "basketball", Shape.SPHERE, (0.24, 0.24, 0.24), 0.6),
    box("clothes", "folded clothes (the pilot study's folded cloth)", 300, 420, 70, 1.04),
    box("lbox", "large cardboard box", 390, 400, 280, 1.16),
    box("cardboard", "cardboard plank", 355, 560, 15, 0.21),
    box("bag", "backpack, lying flat", 395, 460, 35, 1.3),
    box("book", "hardcover book (pilot study)", 170, 240, 40, 0.8),
    box("stool", "child's stool as a box proxy (pilot study)", 300, 300, 250, 1.5),
)
_BY_NAME = {obj.name: obj for obj in _CATALOGUE}

DATASET_OBJECTS: tuple[str, ...] = tuple(obj.name for obj in _CATALOGUE[:10])
STUDY_OBJECTS: tuple[str, ...] = ("clothes", "book", "stool")


def object_names() -> tuple[str, ...]:
    """Every catalogued object name, dataset objects first."""
    return tuple(_BY_NAME)


def get_object(name: str) -> HandoverObject:
    """The catalogued object called ``name``; ConfigError lists the valid names."""
    try:
        return _BY_NAME[name]
    except KeyError:
        raise ConfigError(f"unknown object {name!r}; valid: {', '.join(_BY_NAME)}") from None
