"""The object catalogue: the dataset's ten objects and the pilot study's three."""

from __future__ import annotations

import pytest

from shared.contract import GRIPPER_MAX_OPENING_M
from shared.errors import ConfigError
from shared.objects import (
    DATASET_OBJECTS,
    STUDY_OBJECTS,
    GraspStyle,
    HandoverObject,
    Shape,
    get_object,
    object_names,
)

# (name, bounding box sorted descending in mm, mass kg) as published with the dataset.
DATASET_TABLE = [
    ("pot", (153, 153, 112), 0.6),
    ("dishes", (250, 250, 80), 1.61),
    ("laptop", (342, 240, 25), 1.36),
    ("plush", (380, 380, 150), 0.35),
    ("router", (200, 173, 45), 0.38),
    ("basketball", (240, 240, 240), 0.6),
    ("clothes", (420, 300, 70), 1.04),
    ("lbox", (400, 390, 280), 1.16),
    ("cardboard", (560, 355, 15), 0.21),
    ("bag", (460, 395, 35), 1.3),
]


def test_dataset_objects_use_the_dataset_file_names_in_order() -> None:
    assert DATASET_OBJECTS == tuple(row[0] for row in DATASET_TABLE)
    assert set(STUDY_OBJECTS) <= set(object_names())
    assert len(object_names()) == 12


@pytest.mark.parametrize(("name", "size_mm", "mass_kg"), DATASET_TABLE)
def test_sizes_and_masses_match_the_dataset(name: str, size_mm: tuple[int, int, int], mass_kg: float) -> None:
    obj = get_object(name)
    assert sorted((round(s * 1000) for s in obj.size_m), reverse=True) == list(size_mm)
    assert obj.mass_kg == pytest.approx(mass_kg)


@pytest.mark.parametrize("name", object_names())
def test_grip_width_follows_the_grasp_style(name: str) -> None:
    obj = get_object(name)
    width_y = obj.size_m[1]
    if obj.grasp_style is GraspStyle.PINCH:
        assert obj.size_m[2] < GRIPPER_MAX_OPENING_M
        assert obj.grip_width_m < width_y
        assert obj.closed_opening_m == pytest.approx(obj.size_m[2])
    else:
        assert obj.grip_width_m > width_y
        assert obj.closed_opening_m == 0.0
    assert 0.1 < obj.grip_width_m < 0.6


def test_thin_objects_are_pinched_and_tall_ones_pressed() -> None:
    assert get_object("book").grasp_style is GraspStyle.PINCH
    assert get_object("cardboard").grasp_style is GraspStyle.PINCH
    assert get_object("stool").grasp_style is GraspStyle.PRESS
    assert get_object("dishes").grasp_style is GraspStyle.PRESS  # 80 mm: the full opening, no clearance


def test_unknown_object_lists_the_valid_names() -> None:
    with pytest.raises(ConfigError, match="valid: pot, dishes"):
        get_object("teapot")


@pytest.mark.parametrize(
    ("shape", "size_m", "mass_kg"),
    [
        (Shape.BOX, (0.2, 0.2, 0.0), 1.0),
        (Shape.BOX, (0.2, 0.2, 0.2), -1.0),
        (Shape.CYLINDER, (0.2, 0.3, 0.1), 1.0),
        (Shape.SPHERE, (0.2, 0.2, 0.1), 1.0),
        (Shape.BOX, (0.2, 0.2, float("nan")), 1.0),
    ],
)
def test_invalid_objects_are_refused(shape: Shape, size_m: tuple[float, float, float], mass_kg: float) -> None:
    with pytest.raises(ConfigError):
        HandoverObject("thing", "invalid", shape, size_m, mass_kg)
