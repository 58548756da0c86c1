"""Baseline: straight toward the receiver's hands, speed limit, standoff, missing data."""

from __future__ import annotations

import numpy as np
import pytest

from shared.learning import BaselinePlanner, PlannerInput, StraightLineController


def test_moves_straight_with_speed_limit_and_stops_at_standoff() -> None:
    ctl = StraightLineController(speed_limit_mps=0.5, standoff_m=0.1)
    hand, target = np.zeros(3), np.array([1.0, 0.0, 0.0])
    nxt = ctl.next_position(hand, target, dt_s=0.1)
    np.testing.assert_allclose(nxt, [0.05, 0.0, 0.0])
    for _ in range(100):
        hand = ctl.next_position(hand, target, dt_s=0.1)
    np.testing.assert_allclose(hand, [0.9, 0.0, 0.0])
    assert ctl.arrived(hand, target)
    with pytest.raises(ValueError):
        StraightLineController(speed_limit_mps=0.0)


def test_planner_pairs_hands_face_to_face_and_holds_on_missing_data() -> None:
    planner = BaselinePlanner(rate_hz=10.0, speed_limit_mps=1.0, standoff_m=0.0)
    obs = PlannerInput(0.0, receiver_left=[1.0, -0.2, 1.0], receiver_right=[1.0, 0.2, 1.0],
                       robot_left=[0.2, 0.2, 1.0], robot_right=[0.2, -0.2, 1.0])
    out = planner.step(obs)
    np.testing.assert_allclose(out.left, [0.3, 0.2, 1.0])  # robot left -> receiver right (+y)
    np.testing.assert_allclose(out.velocity_right, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(out.phase, [1.0, 0.0, 0.0])
    blind = planner.step(PlannerInput(0.1, [np.nan] * 3, [np.nan] * 3, out.left, out.right))
    np.testing.assert_allclose(blind.left, [0.4, 0.2, 1.0])  # held the last receiver position
    fresh = BaselinePlanner(rate_hz=10.0)
    held = fresh.step(PlannerInput(0.0, [np.nan] * 3, [np.nan] * 3, [0.2, 0.2, 1.0], [0.2, -0.2, 1.0]))
    np.testing.assert_allclose(held.left, [0.2, 0.2, 1.0]) and np.testing.assert_allclose(held.velocity_left, 0.0)
