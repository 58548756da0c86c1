"""The meeting-height climb and the sideways move to the receiver: shared by the horizontal
gap's progress, monotone, done when met."""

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
        z += climb.velocities([0.0, 0.0, z], [float(gap), 0.0], height_m)[1] / RATE_HZ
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
    climb.velocities([0.0, 0.0, 1.0], [0.4, 0.0], 1.1)
    climb.velocities([0.0, 0.0, 1.0], [0.2, 0.0], 1.1)
    assert climb.progress > 0.4
    climb.reset()
    assert climb.progress == 0.0
    with pytest.raises(ValueError, match="rate_hz"):
        MeetingHeight(0.0)


def test_the_hands_reach_the_receivers_side_when_they_reach_the_receiver() -> None:
    """Sideways, the hands close the same share of their offset as of the gap: half-way there,
    half the offset is gone; met, all of it, and a receiver straight ahead adds nothing."""
    climb = MeetingHeight(RATE_HZ)
    x, y = 0.0, 0.0
    ys = []
    for meeting_x in np.linspace(0.6, 0.45, 60):  # the receiver comes 0.15 m closer meanwhile
        x += (meeting_x - x) * 0.05  # GMR's approach, on its own timing
        vy, _ = climb.velocities([x, y, 1.0], [float(meeting_x), -0.05], 1.0)
        y += vy / RATE_HZ
        ys.append((climb.progress, y))
    progress, side = np.array(ys).T
    assert np.all(np.diff(side) <= 0.0)  # only ever toward the receiver's side
    # each step's share applies to the offset left, which includes the gap's own sideways part
    np.testing.assert_allclose(side, -0.05 * progress, atol=0.004)
    assert progress[-1] > 0.9 and side[-1] < -0.045
    straight = MeetingHeight(RATE_HZ)
    assert all(straight.velocities([x, 0.0, 1.0], [0.6, 0.0], 1.0)[0] == 0.0 for x in np.linspace(0.0, 0.5, 10))
