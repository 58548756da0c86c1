"""Bimanual IK on the real model with PlaCo: reach, limits, clearance, bad input, holding, speed."""

from __future__ import annotations

import numpy as np
import pytest

from shared.errors import ContractError
from shared.kinematics import BimanualIK, IkConfig

DT_S = 0.01
TOL = 1e-9


@pytest.fixture(scope="module")
def shared_ik() -> BimanualIK:
    return BimanualIK(IkConfig())


@pytest.fixture()
def ik(shared_ik: BimanualIK) -> BimanualIK:
    """One solver for the module (building it is the slow part), a fresh handover per test."""
    shared_ik.reset()
    return shared_ik


def _assert_safe(ik: BimanualIK, q: np.ndarray, q_prev: np.ndarray) -> None:
    """Within limits, within one velocity step of the previous command, clear of the other arm."""
    lim = ik.limits
    assert np.all(q >= lim.lower - TOL) and np.all(q <= lim.upper + TOL)
    assert np.all(np.abs(q - q_prev) <= lim.velocity * ik.config.velocity_scale * DT_S + TOL)
    assert ik.min_arm_distance_m(q) >= ik.config.self_collision_margin_m - 1e-9


def _relative_rotation_deg(ik: BimanualIK, q: np.ndarray, R_ref: np.ndarray) -> float:
    left, right = ik.tcp_transforms(q)
    R = left[:3, :3].T @ right[:3, :3]
    return float(np.degrees(np.arccos(np.clip((np.trace(R @ R_ref.T) - 1) / 2, -1, 1))))


def test_reaches_facing_hand_targets_within_a_millimetre(ik: BimanualIK) -> None:
    """Targets as the planners send them: the two hands facing each other along the grip
    vector, here the rest hands moved together by ~8 cm and apart by ~2 cm. (The forward
    kinematics of a random posture is no such target: its approach axes need not face, and
    4-6 of 40 such targets near rest ended 1.2-2.9 mm off at a joint limit, with the
    untilted mount too.)"""
    rng = np.random.default_rng(1)
    rest = np.array(ik.config.rest_posture_rad)
    rest_left, rest_right = ik.tcp_positions(rest)
    for _ in range(6):
        ik.reset()
        shift = rng.normal(0.0, 0.08, 3)
        left, right = rest_left + shift + rng.normal(0.0, 0.02, 3), rest_right + shift + rng.normal(0.0, 0.02, 3)
        q = rest.copy()
        for _ in range(150):
            res = ik.step(left, right, left - right, q, DT_S)
            q = res.q
        assert res.reached_left and res.reached_right
        assert max(res.error_left_m, res.error_right_m) < 1e-3


def test_random_targets_and_measurements_never_break_limits_step_or_clearance(ik: BimanualIK) -> None:
    """Whatever arrives, each command is one velocity step from the previous command."""
    rng = np.random.default_rng(2)
    rest = np.array(ik.config.rest_posture_rad)
    q_prev = rest.copy()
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
        for k in range(40):
            # the measured q lags, sticks, jumps (teleport), leaves the limits or is missing
            lag = [q_prev, q_prev + rng.normal(0, 0.05, 14), rest, q_prev + rng.normal(0, 1.0, 14),
                   np.full(14, np.nan)][k % 5]
            res = ik.step(left, right, grip, np.clip(lag, ik.limits.lower - 0.5, ik.limits.upper + 0.5), DT_S)
            _assert_safe(ik, res.q, q_prev)
            q_prev = res.q
        if kind in ("unreachable", "huge"):
            assert not (res.reached_left and res.reached_right) and res.limited


def test_command_speed_is_bounded_by_previous_command_not_measurement(ik: BimanualIK) -> None:
    """A lagging servo does not slow the command: it advances a full step per cycle from
    the last command, even though the measured q stays behind."""
    q_meas = np.array(ik.config.rest_posture_rad)
    left, right = ik.tcp_positions(q_meas)
    step = ik.limits.velocity * DT_S
    q_prev = ik.step(left, right, left - right, q_meas, DT_S).q
    moved = []
    for _ in range(5):  # a far target; the arm is stuck at q_meas
        res = ik.step(left + [0.3, 0.0, -0.2], right + [0.3, 0.0, -0.2], left - right, q_meas, DT_S)
        assert np.all(np.abs(res.q - q_prev) <= step + TOL)
        moved.append(float(np.max(np.abs(res.q - q_meas))))
        q_prev = res.q
    assert moved[-1] > 2.5 * float(np.max(step))  # farther from q_meas than one step could reach


def test_command_stays_within_tracking_bound_of_a_stuck_arm(ik: BimanualIK) -> None:
    q_meas = np.array(ik.config.rest_posture_rad)
    left, right = ik.tcp_positions(q_meas)
    bound = ik.config.max_tracking_error_rad
    for _ in range(60):
        res = ik.step(left + [0.3, 0.1, -0.3], right + [0.3, -0.1, -0.3], left - right, q_meas, DT_S)
        assert np.all(np.abs(res.q - q_meas) <= bound + TOL)
    assert float(np.max(np.abs(res.q - q_meas))) == pytest.approx(bound)  # the bound did bind


def test_teleported_arm_moves_the_command_at_bounded_speed_and_reset_follows(ik: BimanualIK) -> None:
    rest = np.array(ik.config.rest_posture_rad)
    left, right = ik.tcp_positions(rest)
    q_prev = ik.step(left, right, left - right, rest, DT_S).q
    moved = rest + 0.4  # the arm was moved by hand between two cycles
    res = ik.step(left, right, left - right, moved, DT_S)
    assert np.all(np.abs(res.q - q_prev) <= ik.limits.velocity * DT_S + TOL)
    ik.reset()  # new handover: start from wherever the arm is now
    res = ik.step(*ik.tcp_positions(moved), np.zeros(3), moved, DT_S)
    assert np.all(np.abs(res.q - moved) <= ik.limits.velocity * DT_S + TOL)


def _diagonal_hold(ik: BimanualIK) -> tuple[list[np.ndarray], np.ndarray, float]:
    """Hold at rest, then carry the grip (constant vector) 15 cm forward, 5 cm left and 20 cm down at
    0.2 m/s, commands fed back as the measured q (perfect servos). It was 25 cm forward before
    the bases were tilted, which now ends beyond the arms' reach at that height (x 0.60 m at
    z 0.75 m, docs/robot.md): stretched arms cannot keep both hold tasks."""
    q = np.array(ik.config.rest_posture_rad)
    ik.hold(q)
    left0, right0 = ik.tcp_positions(q)
    grip = left0 - right0
    R0 = ik.tcp_transforms(q)[0][:3, :3].T @ ik.tcp_transforms(q)[1][:3, :3]
    qs = []
    steps = 160
    for k in range(1, steps + 40):
        shift = np.array([0.15, 0.05, -0.2]) * min(k / steps, 1.0)
        q = ik.step(left0 + shift, right0 + shift, grip, q, DT_S).q
        qs.append(q)
    return qs, R0, float(np.linalg.norm(grip))


def test_holding_keeps_relative_orientation_and_width_along_a_diagonal(ik: BimanualIK) -> None:
    qs, R0, width = _diagonal_hold(ik)
    assert max(_relative_rotation_deg(ik, q, R0) for q in qs) < 0.5
    widths = [float(np.linalg.norm(np.subtract(*ik.tcp_positions(q)))) for q in qs]
    assert max(abs(w - width) for w in widths) < 1e-4
    ik.release()
    assert not ik.holding


def test_without_holding_the_hands_twist_on_the_same_path() -> None:
    """The relative-orientation test above is not vacuous: with the hold tasks off the
    same diagonal twists the hands by more than the bound."""
    ik = BimanualIK(IkConfig(hold_orientation_weight=0.0, hold_position_weight=0.0, self_collisions=False))
    qs, R0, _ = _diagonal_hold(ik)
    assert max(_relative_rotation_deg(ik, q, R0) for q in qs) > 0.5


def test_hold_rejects_invalid_q(ik: BimanualIK) -> None:
    with pytest.raises(ContractError):
        ik.hold([np.nan] * 14)
    assert not ik.holding


def test_measured_q_outside_limits_moves_back_at_bounded_speed(ik: BimanualIK) -> None:
    q_meas = np.array(ik.config.rest_posture_rad)
    q_meas[3] = ik.limits.upper[3] + 0.5  # left elbow far outside its range, no previous command
    res = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], q_meas, DT_S)
    step = ik.limits.velocity[3] * DT_S
    assert res.q[3] == pytest.approx(q_meas[3] - step) and res.limited
    ik.reset()
    q_meas[3] = ik.limits.upper[3] + 0.5 * step  # within one step: lands inside the range
    res = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], q_meas, DT_S)
    assert res.q[3] <= ik.limits.upper[3]


@pytest.mark.parametrize("bad_q", [np.full(14, np.nan), np.zeros(3), "q"])
def test_invalid_measurement_or_dt_holds_the_previous_command(ik: BimanualIK, bad_q: object) -> None:
    q = np.array(ik.config.rest_posture_rad)
    q_prev = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], q, DT_S).q
    res = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], bad_q, DT_S)
    assert res.status == "invalid_measurement"
    assert np.all(np.abs(res.q - q_prev) <= ik.limits.velocity * DT_S + TOL)
    held = ik.step([0.4, 0.2, 1.0], [0.4, -0.2, 1.0], [0, 0.4, 0], q, float("nan"))
    assert held.status == "invalid_dt" and np.array_equal(held.q, res.q)


def test_without_self_collision_model_still_safe() -> None:
    ik = BimanualIK(IkConfig(self_collisions=False))
    q = np.array(ik.config.rest_posture_rad)
    res = ik.step([0.5, 0.2, 1.0], [0.5, -0.2, 1.0], [0, 0.4, 0], q, DT_S)
    assert res.min_arm_distance_m == float("inf")
    assert np.all(np.abs(res.q - q) <= ik.limits.velocity * DT_S + TOL)


def _finger_axis_tilt_deg(ik: BimanualIK, qs: list[np.ndarray], q0: np.ndarray) -> float:
    """Largest angle between a TCP's finger axis (y) and its direction at q0, both hands."""
    start = [T[:3, 1] for T in ik.tcp_transforms(q0)]
    worst = 0.0
    for q in qs:
        for axis0, T in zip(start, ik.tcp_transforms(q)):
            worst = max(worst, float(np.degrees(np.arccos(np.clip(axis0 @ T[:3, 1], -1.0, 1.0)))))
    return worst


def test_holding_keeps_the_object_level_along_a_diagonal(ik: BimanualIK) -> None:
    qs, _, _ = _diagonal_hold(ik)
    assert _finger_axis_tilt_deg(ik, qs, np.array(ik.config.rest_posture_rad)) < 2.0


def test_without_the_level_task_the_pair_rolls_on_the_same_path() -> None:
    ik = BimanualIK(IkConfig(hold_level_weight=0.0, self_collisions=False))
    qs, _, _ = _diagonal_hold(ik)
    assert _finger_axis_tilt_deg(ik, qs, np.array(ik.config.rest_posture_rad)) > 2.0


class _AlwaysAvoiding(BimanualIK):
    """The IK as it was: PlaCo's self-collision constraint in every solve."""

    def _avoid_only_when_near(self, clearance_m: float | None) -> None:
        pass


def test_the_collision_constraint_is_left_out_only_where_it_adds_nothing() -> None:
    """Hands closing from 36 cm to crossing and back: the arms pass within the trigger and
    far from it. Leaving the constraint out while no pair is within the trigger gives the
    same commands, bit for bit, as keeping it in every solve."""
    lean, full = BimanualIK(IkConfig()), _AlwaysAvoiding(IkConfig())
    q_lean = q_full = np.array(lean.config.rest_posture_rad)
    left0, right0 = lean.tcp_positions(q_lean)
    near = far = 0
    for k in range(240):
        close = 0.5 - 0.5 * np.cos(2 * np.pi * k / 240)  # 0 -> 1 -> 0
        shift = np.array([0.1 * close, -0.22 * close, 0.0])
        left, right = left0 + shift, right0 - shift
        q_lean = lean.step(left, right, left - right, q_lean, DT_S).q
        q_full = full.step(left, right, left - right, q_full, DT_S).q
        np.testing.assert_array_equal(q_lean, q_full)
        avoiding = lean._avoidance is not None  # noqa: SLF001 (which branch the step took)
        near, far = near + avoiding, far + (not avoiding)
    assert near > 10 and far > 10
