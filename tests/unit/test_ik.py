"""Bimanual IK on the real model with PlaCo: reach, limits, clearance, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from shared.kinematics import BimanualIK, IkConfig

DT_S = 0.01
TOL = 1e-9


@pytest.fixture(scope="module")
def ik() -> BimanualIK:
    return BimanualIK(IkConfig())


def _assert_safe(ik: BimanualIK, q: np.ndarray, q_meas: np.ndarray) -> None:
    lim = ik.limits
    assert np.all(q >= lim.lower - TOL) and np.all(q <= lim.upper + TOL)
    assert np.all(np.abs(q - q_meas) <= lim.velocity * ik.config.velocity_scale * DT_S + TOL)
    assert ik.min_arm_distance_m(q) >= ik.config.self_collision_margin_m - 1e-9


def test_reaches_fk_targets_within_a_millimetre(ik: BimanualIK) -> None:
    rng = np.random.default_rng(1)
    rest = np.array(ik.config.rest_posture_rad)
    for _ in range(6):
        q_goal = np.clip(rest + rng.normal(0, 0.3, 14), ik.limits.lower, ik.limits.upper)
        left, right = ik.tcp_positions(q_goal)
        q = rest.copy()
        for _ in range(150):
            res = ik.step(left, right, left - right, q, DT_S)
            q = res.q
        assert res.reached_left and res.reached_right
        assert max(res.error_left_m, res.error_right_m) < 1e-3


def test_random_targets_never_break_limits_or_clearance(ik: BimanualIK) -> None:
    rng = np.random.default_rng(2)
    q = np.array(ik.config.rest_posture_rad)
    kinds = ["reachable", "unreachable", "crossing", "huge", "nan"]
    for episode in range(15):
        kind = kinds[episode % len(kinds)]
        if kind == "reachable":
            left, right = rng.uniform([0.2, -0.1, 0.7], [0.7, 0.5, 1.3]), rng.uniform([0.2, -0.5, 0.7], [0.7, 0.1, 1.3])
        elif kind == "unreachable":
            left, right = rng.uniform([1.2, 0.5, 0.0], [2.0, 1.5, 2.5], 3), rng.uniform([1.2, -1.5, 0.0], [2.0, -0.5, 2.5])
        elif kind == "crossing":  # each hand aims at the other side: the arms must not pass through each other
            left, right = np.array([0.45, -0.25, 1.0]), np.array([0.45, 0.25, 1.0])
        elif kind == "huge":
            left, right = np.array([1e9, -1e9, 1e9]), np.array([-1e12, 0.0, 0.0])
        else:
            left, right = np.array([np.nan, 0.0, 1.0]), np.array([0.4, -0.2, np.inf])
        grip = left - right if kind not in ("huge", "nan") else np.array([np.nan] * 3)
        for _ in range(40):
            res = ik.step(left, right, grip, q, DT_S)
            _assert_safe(ik, res.q, q)
            q = res.q
        if kind in ("unreachable", "huge"):
            assert not (res.reached_left and res.reached_right) and res.limited


def test_crossing_targets_keep_margin_when_arms_meet(ik: BimanualIK) -> None:
    q = np.array(ik.config.rest_posture_rad)
    for _ in range(200):
        res = ik.step([0.45, -0.3, 1.0], [0.45, 0.3, 1.0], [0.0, -0.6, 0.0], q, DT_S)
        _assert_safe(ik, res.q, q)
        q = res.q
    assert res.min_arm_distance_m < 0.1  # the arms did come close: the margin was exercised


def test_measured_q_outside_limits_moves_back_at_bounded_speed(ik: BimanualIK) -> None:
    q_meas = np.array(ik.config.rest_posture_rad)
    q_meas[3] = ik.limits.upper[3] + 0.5  # left elbow far outside its range
    res = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], q_meas, DT_S)
    step = ik.limits.velocity[3] * DT_S
    assert res.q[3] == pytest.approx(q_meas[3] - step) and res.limited
    q_meas[3] = ik.limits.upper[3] + 0.5 * step  # within one step: lands inside the range
    res = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], q_meas, DT_S)
    assert res.q[3] <= ik.limits.upper[3]


@pytest.mark.parametrize("bad_q", [np.full(14, np.nan), np.zeros(3), "q"])
def test_invalid_measurement_or_dt_holds(ik: BimanualIK, bad_q: object) -> None:
    res = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], bad_q, DT_S)
    assert res.status == "invalid_measurement"
    assert np.all(res.q >= ik.limits.lower) and np.all(res.q <= ik.limits.upper)
    q = np.array(ik.config.rest_posture_rad)
    held = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], q, float("nan"))
    assert held.status == "invalid_dt" and np.allclose(held.q, q)


def test_without_self_collision_model_still_safe() -> None:
    ik = BimanualIK(IkConfig(self_collisions=False))
    q = np.array(ik.config.rest_posture_rad)
    res = ik.step([0.5, 0.2, 1.0], [0.5, -0.2, 1.0], [0, 0.4, 0], q, DT_S)
    assert res.min_arm_distance_m == float("inf")
    assert np.all(np.abs(res.q - q) <= ik.limits.velocity * DT_S + TOL)
