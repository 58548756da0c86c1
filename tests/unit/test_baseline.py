"""Baseline: straight toward the receiver's hands, speed limit, standoff, missing data."""

from __future__ import annotations

import numpy as np
import pytest

from shared.learning import StraightLineController
from shared.planning import BaselinePlanner, PlanLimits, PlannerInput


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


def test_goes_back_to_its_start_once_the_robot_has_let_go() -> None:
    planner = BaselinePlanner(rate_hz=10.0, speed_limit_mps=1.0, standoff_m=0.0)
    start_left, start_right = np.array([0.2, 0.2, 1.0]), np.array([0.2, -0.2, 1.0])
    receiver = {"receiver_left": [0.6, -0.2, 1.0], "receiver_right": [0.6, 0.2, 1.0]}
    out = planner.step(PlannerInput(0.0, robot_left=start_left, robot_right=start_right, **receiver))
    for i in range(3):
        out = planner.step(PlannerInput(0.1 * (i + 1), robot_left=out.left, robot_right=out.right, **receiver))
    assert out.left[0] > 0.5  # chased the receiver's hands while holding
    for i in range(10):  # the receiver keeps its hands where they are: the robot must not follow
        out = planner.step(PlannerInput(1.0 + 0.1 * i, robot_left=out.left, robot_right=out.right,
                                        robot_holds=False, **receiver))
    np.testing.assert_allclose(out.left, start_left, atol=1e-9)
    np.testing.assert_allclose(out.right, start_right, atol=1e-9)
    np.testing.assert_allclose(out.phase, [0.0, 0.0, 1.0])


def test_reports_transfer_when_the_hands_stop_closing_in() -> None:
    planner = BaselinePlanner(rate_hz=10.0, standoff_m=0.05)
    receiver = {"receiver_left": [0.6, -0.2, 1.0], "receiver_right": [0.6, 0.2, 1.0]}
    blocked_left, blocked_right = np.array([0.4, 0.2, 1.0]), np.array([0.4, -0.2, 1.0])  # 0.2 m short, stuck
    phases = [planner.step(PlannerInput(0.1 * i, robot_left=blocked_left, robot_right=blocked_right,
                                        **receiver)).phase for i in range(3)]
    np.testing.assert_allclose(phases[0], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(phases[-1], [0.0, 1.0, 0.0])


def test_plan_runs_ahead_of_a_lagging_robot_but_stays_within_the_lead() -> None:
    """The prediction integrates from the planner's own plan: a position-servoed arm that
    lags its command must not slow the plan down, and a blocked one must anchor it."""
    planner = BaselinePlanner(rate_hz=10.0, speed_limit_mps=0.1, standoff_m=0.0, limits=PlanLimits(max_lead_m=0.05))
    receiver = {"receiver_left": [1.0, -0.2, 1.0], "receiver_right": [1.0, 0.2, 1.0]}
    robot_left, robot_right = np.array([0.2, 0.2, 1.0]), np.array([0.2, -0.2, 1.0])
    out = planner.step(PlannerInput(0.0, robot_left=robot_left, robot_right=robot_right, **receiver))
    lagging = planner.step(PlannerInput(0.1, robot_left=robot_left + [0.005, 0, 0], robot_right=robot_right,
                                        **receiver))
    np.testing.assert_allclose(lagging.left, [0.22, 0.2, 1.0])  # own plan + v*dt, not measured + v*dt
    for i in range(10):  # the robot never moves: the plan stays max_lead_m (+ one step) ahead
        out = planner.step(PlannerInput(0.2 + 0.1 * i, robot_left=robot_left, robot_right=robot_right, **receiver))
    assert np.linalg.norm(out.left - robot_left) == pytest.approx(0.05 + 0.01)
    with pytest.raises(ValueError, match="max_lead_m"):
        PlanLimits(max_lead_m=0.0)


def _drive(planner: BaselinePlanner, steps: int, **inputs) -> list:
    """``steps`` observations in which the robot follows the plan exactly."""
    left, right = np.array([0.2, 0.2, 1.0]), np.array([0.2, -0.2, 1.0])
    outputs = []
    for i in range(steps):
        out = planner.step(PlannerInput(0.1 * i, robot_left=left, robot_right=right, **inputs))
        left, right = out.left, out.right
        outputs.append(out)
    return outputs


def test_acceleration_limit_ramps_the_planned_speed_up() -> None:
    receiver = {"receiver_left": [2.0, -0.2, 1.0], "receiver_right": [2.0, 0.2, 1.0]}
    free = _drive(BaselinePlanner(rate_hz=10.0, speed_limit_mps=1.0, standoff_m=0.0), 6, **receiver)
    limited = _drive(BaselinePlanner(rate_hz=10.0, speed_limit_mps=1.0, standoff_m=0.0,
                                     limits=PlanLimits(max_accel_mps2=2.0)), 6, **receiver)
    assert np.linalg.norm(free[0].velocity_left) == pytest.approx(1.0)  # the paper's law jumps to full speed
    speeds = [float(np.linalg.norm(out.velocity_left)) for out in limited]
    np.testing.assert_allclose(speeds, [0.2, 0.4, 0.6, 0.8, 1.0, 1.0], atol=1e-9)


def test_approach_limit_slows_the_object_into_the_receivers_hands() -> None:
    # object centre midway between the robot hands (x 0.2 + travel); contact when the
    # receiver's hands are 0.3 m further along x; they wait at x 0.6, so the gap is 0.1 m.
    receiver = {"receiver_left": [0.6, -0.2, 1.0], "receiver_right": [0.6, 0.2, 1.0], "contact_x_m": 0.3}
    limits = PlanLimits(approach_time_s=0.5)
    outputs = _drive(BaselinePlanner(rate_hz=10.0, speed_limit_mps=1.0, standoff_m=0.0, limits=limits), 30, **receiver)
    gaps = [0.6 - out.left[0] - 0.3 for out in outputs]
    assert outputs[0].velocity_left[0] == pytest.approx(0.1 / 0.5)  # gap / approach time, not 1 m/s
    assert all(later < earlier for earlier, later in zip(gaps, gaps[1:]))  # always closing in
    assert 0.0 < gaps[-1] < 0.01  # and never through the hands
    np.testing.assert_allclose(outputs[5].velocity_left, outputs[5].velocity_right)  # both alike: grip kept


def test_hands_brake_before_a_workspace_wall_instead_of_hitting_it() -> None:
    receiver = {"receiver_left": [2.0, -0.2, 1.0], "receiver_right": [2.0, 0.2, 1.0]}
    box = ((0.0, -1.0, 0.5), (0.5, 1.0, 1.5))  # x stops at 0.5 m, far short of the receiver
    limits = PlanLimits(max_accel_mps2=2.0, workspace_m=(box, box))
    outputs = _drive(BaselinePlanner(rate_hz=10.0, speed_limit_mps=1.0, standoff_m=0.0, limits=limits), 40, **receiver)
    x = np.array([out.left[0] for out in outputs])
    speeds = np.array([np.linalg.norm(out.velocity_left) for out in outputs])
    assert np.all(x <= 0.5 + 1e-9) and x[-1] > 0.49  # up to the wall, never through it
    peak = int(np.argmax(speeds))
    assert speeds[peak] > 0.5  # it did get going
    # it slowed down before the wall: its last moving step is slower than one step of the
    # acceleration limit, and braking was about that limit (the discrete braking curve is
    # exact only from a state on it, hence 10 %)
    moving = speeds[speeds > 1e-9]
    assert moving[-1] <= 2.0 * 0.1
    assert np.all(np.diff(speeds[peak:]) >= -1.1 * 2.0 * 0.1)
    np.testing.assert_allclose([o.velocity_left for o in outputs], [o.velocity_right for o in outputs])
