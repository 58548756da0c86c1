"""The meeting-height climb: shared by the horizontal gap's progress, monotone, done when met."""

from __future__ import annotations

import numpy as np
import pytest

from shared.planning.meeting_height import MET_GAP_M, MeetingHeight

RATE_HZ = 100.0


def _climb(gaps_m: np.ndarray, height_m: float = 1.1, start_z_m: float = 1.0) -> np.ndarray:
    """Hands whose horizontal gap to the meeting point follows ``gaps_m`` and whose height moves
    only by the climb: the heights, one per step."""
    climb = MeetingHeight(RATE_HZ)
    z = start_z_m
    heights = []
    for gap in gaps_m:
        z += climb.z_velocity([0.0, 0.0, z], [float(gap), 0.0], height_m) / RATE_HZ
        heights.append(z)
    return np.array(heights)


def test_the_height_closes_in_step_with_the_gap_and_arrives_with_it() -> None:
    s = np.linspace(0.0, 1.0, 101)
    gaps = MET_GAP_M + 0.4 * (1.0 - (10 * s**3 - 15 * s**4 + 6 * s**5))  # a bell-shaped approach
    heights = _climb(gaps)
    share_of_gap = 1.0 - (gaps - MET_GAP_M) / 0.4
    assert heights == pytest.approx(1.0 + 0.1 * share_of_gap, abs=1e-9)  # a straight line in (gap, height)
    assert heights[-1] == pytest.approx(1.1, abs=1e-12)
    speeds = np.abs(np.diff(heights)) * RATE_HZ
    assert speeds.max() == pytest.approx(1.875 * 0.1, rel=0.02)  # as bell-shaped as the approach


def test_a_gap_that_stalls_or_jitters_moves_nothing_back() -> None:
    rng = np.random.default_rng(3)
    gaps = np.concatenate([np.linspace(0.43, 0.23, 50), 0.23 + rng.normal(0.0, 0.002, 200)])
    heights = _climb(gaps)
    assert np.all(np.diff(heights) >= 0.0)  # only ever toward the meeting height
    # the stall's noise reads at most as the few millimetres of gap it dips below the best so far
    assert heights[-1] - heights[49] <= 0.1 * 0.01 / 0.2 + 1e-9


def test_met_hands_and_a_growing_gap_add_nothing() -> None:
    assert np.all(_climb(np.full(20, MET_GAP_M * 0.5)) == 1.0)  # started within reach of the receiver
    assert np.all(_climb(np.linspace(0.3, 0.6, 20)) == 1.0)  # the receiver backs away
    after = _climb(np.concatenate([np.linspace(0.3, 0.0, 30), np.full(10, 0.01)]), height_m=1.1)
    assert after[29] == pytest.approx(1.1) and np.all(after[29:] == after[29])  # met: the climb is over


def test_reset_starts_a_new_handover() -> None:
    climb = MeetingHeight(RATE_HZ)
    climb.z_velocity([0.0, 0.0, 1.0], [0.4, 0.0], 1.1)
    climb.z_velocity([0.0, 0.0, 1.0], [0.2, 0.0], 1.1)
    assert climb.progress > 0.4
    climb.reset()
    assert climb.progress == 0.0
    with pytest.raises(ValueError, match="rate_hz"):
        MeetingHeight(0.0)
