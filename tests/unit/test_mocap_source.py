"""MocapFrame, ObjectObservation and the Motive-to-robot calibration validate what they hold."""

from __future__ import annotations

import numpy as np
import pytest

from shared.errors import ConfigError, ContractError
from shared.mocap.calibration import MotiveToRobot
from shared.mocap.source import MocapFrame, ObjectObservation, Phase


def test_frame_converts_and_freezes_positions() -> None:
    frame = MocapFrame(time_s=1.0, left=[1, 2, 3], right=(4, 5, 6), phase="reach")
    assert frame.phase is Phase.REACH and frame.left.dtype == np.float64
    with pytest.raises(ValueError):
        frame.left[0] = 9.0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"left": [1, 2]}, "left must be 3"),
        ({"right": [0, np.nan, 0]}, "right must be finite"),
        ({"phase": "grasp"}, "idle, reach, transfer, retreat"),
        ({"time_s": float("inf")}, "time_s"),
    ],
)
def test_frame_rejects_bad_fields(kwargs: dict, match: str) -> None:
    fields = {"time_s": 0.0, "left": [0, 0, 0], "right": [0, 0, 0], **kwargs}
    with pytest.raises(ContractError, match=match):
        MocapFrame(**fields)


def test_object_observation_bounds_half_width() -> None:
    with pytest.raises(ContractError, match="half_width_m"):
        ObjectObservation(position=[0.5, 0, 1.1], half_width_m=-0.1)


def test_default_calibration_maps_y_up_to_z_up() -> None:
    calibration = MotiveToRobot(translation_m=[0.0, 0.0, 0.05])
    np.testing.assert_allclose(calibration.position([0.5, 1.2, 0.3]), [0.5, -0.3, 1.25])
    np.testing.assert_allclose(calibration.position(np.zeros((2, 3))), [[0, 0, 0.05]] * 2)
    with pytest.raises(ConfigError, match="proper rotation"):
        MotiveToRobot(rotation=np.diag([1.0, 1.0, -1.0]))
