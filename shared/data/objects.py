"""The objects the synthetic generator hands over: the dataset's ten from the shared
catalogue (``shared.objects``), plus stand-ins for the one-handed takes.

``width_m`` is the dimension between the two hands; ``depth_m`` runs from giver to
receiver (each person grasps one half).
"""

from __future__ import annotations

from typing import Final

from shared.objects import DATASET_OBJECTS, HandoverObject, cylinder, get_object

BIMANUAL_OBJECTS: Final[dict[str, HandoverObject]] = {name: get_object(name) for name in DATASET_OBJECTS}

SINGLE_OBJECTS: Final[dict[str, HandoverObject]] = {
    o.name: o for o in (cylinder("bottle", "bottle", 70, 250, 0.5), cylinder("mug", "mug", 90, 100, 0.3))
}
"""Stand-ins for the one-handed takes; the loader ignores ``single`` files anyway."""
