"""Demonstration replay on the caller's clock: interpolation, speed, end behaviour, gaps."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from shared.errors import ConfigError, DatasetError
from shared.mocap.replay import DemonstrationReplay, EndBehaviour, ReplayConfig
from shared.mocap.source import Phase


@dataclass(frozen=True)
class FakeDemonstration:
    """The minimum a dataset Demonstration offers to replay."""

    time_s: np.ndarray
    receiver_left: np.ndarray
    receiver_right: np.ndarray
    object: np.ndarray
    phase: tuple[str, ...]


def demo(samples: int = 11, rate_hz: float = 10.0) -> FakeDemonstration:
    time_s = 5.0 + np.arange(samples) / rate_hz  # recordings need not start at 0
    ramp = np.arange(samples, dtype=float)[:, None] * np.array([0.01, 0.0, 0.0])
    labels = tuple("reach" if i < 4 else "transfer" if i < 7 else "" if i == 7 else "retreat" for i in range(samples))
    return FakeDemonstration(
        time_s=time_s,
        receiver_left=np.array([1.0, -0.2, 1.0]) + ramp,
        receiver_right=np.array([1.0, 0.2, 1.0]) + ramp,
        object=np.array([0.5, 0.0, 1.1]) + ramp,
        phase=labels,
    )


def test_interpolates_between_samples_and_holds_phase() -> None:
    replay = DemonstrationReplay(demo(), start_s=100.0)
    frame = replay.next_frame(100.25)
    assert frame is not None and frame.time_s == 100.25
    np.testing.assert_allclose(frame.left, [1.025, -0.2, 1.0])
    np.testing.assert_allclose(frame.object, [0.525, 0.0, 1.1])
    assert frame.phase is Phase.REACH
    assert replay.next_frame(100.75).phase is None  # blank label at sample 7
    assert replay.next_frame(100.45).phase is Phase.TRANSFER
    assert frame.height_m is None  # a recording without anthropometrics


def test_a_replayed_person_is_as_tall_as_the_dataset_says() -> None:
    @dataclass(frozen=True)
    class Measured(FakeDemonstration):
        receiver_height_m: float = 1.58

    frame = DemonstrationReplay(Measured(**vars(demo())), start_s=0.0).next_frame(0.1)
    assert frame is not None and frame.height_m == 1.58  # what the hsmm planner's meeting height needs


def test_speed_factor_scales_demonstration_time() -> None:
    replay = DemonstrationReplay(demo(), ReplayConfig(speed=2.0), start_s=0.0)
    assert replay.demo_time_s(0.25) == pytest.approx(5.5)


def test_stop_at_end_returns_none() -> None:
    replay = DemonstrationReplay(demo(), start_s=0.0)
    assert replay.next_frame(1.0) is not None
    assert replay.next_frame(1.01) is None and replay.finished


def test_loop_wraps_with_one_sample_period() -> None:
    replay = DemonstrationReplay(demo(), ReplayConfig(at_end="loop"), start_s=0.0)
    first = replay.next_frame(0.0)
    wrapped = replay.next_frame(1.1)  # duration 1.0 s + one 0.1 s sample period
    assert wrapped is not None and first is not None
    np.testing.assert_allclose(wrapped.left, first.left)
    assert replay.next_frame(1.05).left[0] == pytest.approx(1.1)  # held on the last sample


def test_first_call_starts_the_clock() -> None:
    replay = DemonstrationReplay(demo())
    np.testing.assert_allclose(replay.next_frame(42.0).left, [1.0, -0.2, 1.0])


def test_occlusions_are_interpolated() -> None:
    recording = demo()
    left = recording.receiver_left.copy()
    left[3:6] = np.nan
    replay = DemonstrationReplay(
        FakeDemonstration(recording.time_s, left, recording.receiver_right, np.full((11, 3), np.nan), recording.phase),
        start_s=0.0,
    )
    frame = replay.next_frame(0.4)
    np.testing.assert_allclose(frame.left, [1.04, -0.2, 1.0])
    assert frame.object is None  # never tracked


def test_bad_demonstrations_and_configs_raise() -> None:
    recording = demo()
    with pytest.raises(DatasetError, match="increasing"):
        DemonstrationReplay(FakeDemonstration(recording.time_s[::-1], *list(vars(recording).values())[1:]))
    with pytest.raises(DatasetError, match="never tracked"):
        DemonstrationReplay(
            FakeDemonstration(recording.time_s, np.full((11, 3), np.nan), *list(vars(recording).values())[2:])
        )
    with pytest.raises(ConfigError, match="stop, loop"):
        ReplayConfig(at_end="bounce")
    with pytest.raises(ConfigError):
        ReplayConfig(speed=0.0)
    assert ReplayConfig(at_end="loop").at_end is EndBehaviour.LOOP
