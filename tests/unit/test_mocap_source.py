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


def _start(index: int):
    from shared.contract import HandoverStart, HandoverStartDetail

    return HandoverStart(detail=HandoverStartDetail(index=index, object="book", grip_width_m=0.24, shape="box",
                                                    depth_m=0.17, width_m=0.24, height_m=0.04))


def test_a_varied_receiver_is_a_new_person_at_each_handover_start() -> None:
    from shared.mocap import ReceiverParams, ReceiverPerHandover

    asked: list[int] = []

    def params_for(index: int) -> ReceiverParams:
        asked.append(index)
        return ReceiverParams(seed=index, height_m=1.6 + 0.1 * index, arm_span_m=1.6 + 0.1 * index)

    source = ReceiverPerHandover(params_for)
    first = source.receiver
    assert source.next_frame(0.0) is not None
    source.on_handover_start(_start(0))
    source.on_handover_start(_start(1))
    assert asked == [0, 1, 2] and source.receiver is not first
    assert source.receiver.params.height_m == pytest.approx(1.8)
    assert source.counts() == {}


def test_sources_without_per_handover_state_ignore_the_hooks() -> None:
    from shared.mocap import ReactiveReceiver

    receiver = ReactiveReceiver()
    before = receiver.params
    receiver.on_handover_start(_start(0))
    assert receiver.params is before and receiver.counts() == {}
