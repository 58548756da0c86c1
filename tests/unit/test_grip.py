"""Grip stage with the real cvxpy solvers: width, inequalities, oracle, holds."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.errors import SolverError
from shared.grip import GripConfig, closed_form_hands, minimal_rotation, next_grip_vector
from shared.grip.step import GripStatus, GripStep

LEFT0 = np.array([0.40, 0.18, 0.95])
RIGHT0 = np.array([0.40, -0.18, 0.95])
TOL = 1e-6


def _noisy_approach(n: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Predictions drifting toward a receiver at x=0.7, width and tilt wandering, with noise."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        s = i / (n - 1)
        mid = np.array([0.40 + 0.35 * s, 0.05 * np.sin(3 * s), 0.95 + 0.1 * s])
        half = np.array([0.05 * np.sin(5 * s), 0.18 + 0.04 * np.sin(7 * s), 0.03 * s])
        out.append((mid + half + rng.normal(0, 0.01, 3), mid - half + rng.normal(0, 0.01, 3)))
    return out


def _assert_inequalities(cfg: GripConfig, left: np.ndarray, right: np.ndarray,
                         prev: tuple[np.ndarray, np.ndarray]) -> None:
    for x, lo, hi, p in ((left, cfg.left_lower_m, cfg.left_upper_m, prev[0]),
                         (right, cfg.right_lower_m, cfg.right_upper_m, prev[1])):
        assert np.all(x >= np.array(lo) - TOL) and np.all(x <= np.array(hi) + TOL)
        assert np.max(np.abs(x - p)) <= cfg.step_max_m + TOL
        assert x[2] >= cfg.z_min_m - TOL


@pytest.mark.parametrize("solver", ["CLARABEL", "OSQP"])
def test_width_and_inequalities_along_noisy_approach(solver: str) -> None:
    cfg = GripConfig(step_max_m=0.01, left_upper_m=(0.62, 0.8, 1.6), right_upper_m=(0.62, 0.35, 1.6), solver=solver)
    grip = GripStep(cfg)
    grip.reset(LEFT0, RIGHT0)
    prev = (LEFT0, RIGHT0)
    statuses = set()
    for pred_left, pred_right in _noisy_approach(120, seed=7):
        res = grip.step(pred_left, pred_right)
        statuses.add(res.status)
        assert not res.held
        assert res.width_error_m < 1e-4
        assert np.linalg.norm(res.left - res.right) == pytest.approx(np.linalg.norm(LEFT0 - RIGHT0), abs=1e-4)
        assert np.allclose(res.left - res.right, res.grip, atol=1e-9)
        _assert_inequalities(cfg, res.left, res.right, prev)
        prev = (res.left, res.right)
    assert {"closed_form", "qp"} <= statuses <= {"closed_form", "qp", "qp_kept_grip"}


def test_closed_form_equals_cvxpy_when_nothing_binds() -> None:
    rng = np.random.default_rng(11)
    fast, slow = GripStep(), GripStep(GripConfig(closed_form_fast_path=False))
    for step in (fast, slow):
        step.reset(LEFT0, RIGHT0)
    for _ in range(20):
        pred_left = fast._left + rng.normal(0, 0.005, 3)  # small moves: no bound is active
        pred_right = fast._right + rng.normal(0, 0.005, 3)
        a, b = fast.step(pred_left, pred_right), slow.step(pred_left, pred_right)
        assert a.status == "closed_form" and b.status == "qp"
        assert np.allclose(a.left, b.left, atol=1e-6) and np.allclose(a.right, b.right, atol=1e-6)


def test_fast_path_equals_the_array_formulas_bit_for_bit() -> None:
    """The step works on plain floats; the closed form and every violation it checks are the
    array formulas to the last bit, so plain floats change the speed and nothing else."""
    cfg = GripConfig(step_max_m=0.01)
    rng = np.random.default_rng(12)
    step = GripStep(cfg)
    box_lo = [np.array(cfg.left_lower_m), np.array(cfg.right_lower_m)]
    box_hi = [np.array(cfg.left_upper_m), np.array(cfg.right_upper_m)]
    fast = 0
    for i in range(200):
        prev = LEFT0 + rng.normal(0, 0.05, 3), RIGHT0 + rng.normal(0, 0.05, 3)
        hands = [p + rng.normal(0, 0.02 if i % 2 else 0.003, 3) for p in prev]  # half bind, half do not
        box, bound, height = step.constraints
        bound.update(*(p.tolist() for p in prev))
        as_floats = [h.tolist() for h in hands]
        assert box.violation_m(*as_floats) == max(float(np.max(np.maximum(lo - x, x - hi)))
                                                  for x, lo, hi in zip(hands, box_lo, box_hi))
        assert bound.violation_m(*as_floats) == max(float(np.max(np.abs(x - p))) for x, p in zip(hands, prev)) - 0.01
        assert height.violation_m(*as_floats) == cfg.z_min_m - min(hands[0][2], hands[1][2])
        step.reset(*prev)
        res = step.step(*hands)
        if res.status == "closed_form":
            mid, half = 0.5 * (hands[0] + hands[1]), 0.5 * res.grip
            assert np.array_equal(res.left, mid + half) and np.array_equal(res.right, mid - half)
            fast += 1
    assert 50 < fast < 200


def test_qp_beats_any_feasible_point_when_bound_binds() -> None:
    grip = GripStep(GripConfig(step_max_m=0.01))
    grip.reset(LEFT0, RIGHT0)
    pred_left, pred_right = LEFT0 + [0.2, 0.0, 0.0], RIGHT0 + [0.2, 0.0, 0.0]
    res = grip.step(pred_left, pred_right)
    assert res.status == "qp"
    assert np.allclose(res.left, LEFT0 + [0.01, 0.0, 0.0], atol=1e-6)  # full step toward the prediction


def test_infeasible_box_holds_with_status() -> None:
    narrow = GripConfig(left_lower_m=(0.15, -0.1, 0.3), left_upper_m=(0.9, 0.1, 1.6),
                        right_lower_m=(0.15, -0.1, 0.3), right_upper_m=(0.9, 0.1, 1.6))
    grip = GripStep(narrow)
    grip.reset(LEFT0, RIGHT0)  # 0.36 m apart in y cannot fit two boxes 0.2 m apart
    res = grip.step(LEFT0, RIGHT0)
    assert res.status == GripStatus.HELD_INFEASIBLE and res.held
    assert np.array_equal(res.left, LEFT0) and np.array_equal(res.right, RIGHT0)


@pytest.mark.parametrize("bad", [[np.nan, 0.0, 1.0], [np.inf, 0.0, 1.0], [1.0, 2.0], "x", None])
def test_invalid_prediction_holds(bad: object) -> None:
    grip = GripStep()
    grip.reset(LEFT0, RIGHT0)
    good = grip.step(LEFT0 + 0.005, RIGHT0 + 0.005)
    res = grip.step(bad, RIGHT0)
    assert res.status == GripStatus.HELD_INVALID
    assert np.array_equal(res.left, good.left) and np.array_equal(res.right, good.right)
    assert grip.step(LEFT0, RIGHT0).status == "closed_form"  # recovers on the next good input


def test_step_before_reset_and_bad_reset_raise() -> None:
    with pytest.raises(SolverError):
        GripStep().step(LEFT0, RIGHT0)
    with pytest.raises(SolverError):
        GripStep().reset([np.nan, 0, 0], RIGHT0)


def test_direction_jump_stays_feasible() -> None:
    """A 90-degree jump of the predicted direction is followed within the step bound."""
    cfg = GripConfig(step_max_m=0.01)
    grip = GripStep(cfg)
    grip.reset(LEFT0, RIGHT0)
    mid = 0.5 * (LEFT0 + RIGHT0)
    for _ in range(40):
        res = grip.step(mid + [0.18, 0.0, 0.0], mid - [0.18, 0.0, 0.0])
        assert not res.held and res.width_error_m < 1e-9
    assert np.allclose(res.grip / np.linalg.norm(res.grip), [1.0, 0.0, 0.0], atol=1e-6)


unit_vectors = st.lists(st.floats(-1, 1), min_size=3, max_size=3).map(np.array).filter(
    lambda v: np.linalg.norm(v) > 1e-3
)


@settings(max_examples=200, deadline=None)
@given(unit_vectors, unit_vectors)
def test_minimal_rotation_is_a_rotation_onto_target(a: np.ndarray, b: np.ndarray) -> None:
    rot = minimal_rotation(a, b)
    assert np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) and np.linalg.det(rot) == pytest.approx(1.0)
    assert np.allclose(rot @ (a / np.linalg.norm(a)), b / np.linalg.norm(b), atol=1e-7)
    assert np.allclose(rot @ np.cross(a, b), np.cross(a, b), atol=1e-9)  # minimal: axis fixed


def test_grip_vector_degenerate_cases() -> None:
    g = np.array([0.0, 0.36, 0.0])
    assert np.allclose(next_grip_vector(g, g, np.zeros(3)), g)  # zero prediction: keep
    flipped = next_grip_vector(g, g, -g)  # antiparallel: half turn, same length
    assert np.allclose(flipped, -g, atol=1e-12)
    capped = next_grip_vector(g, g, np.array([0.36, 0.0, 0.0]), max_angle_rad=0.1)
    assert np.linalg.norm(capped) == pytest.approx(0.36)
    assert np.arccos(np.dot(capped, g) / 0.36**2) == pytest.approx(0.1)


def test_closed_form_is_the_constrained_minimiser() -> None:
    rng = np.random.default_rng(5)
    p_l, p_r, g = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    x_l, x_r = closed_form_hands(p_l, p_r, g)
    assert np.allclose(x_l - x_r, g)
    # KKT: gradients of the two residuals are opposite (one multiplier for the equality).
    assert np.allclose(x_l - p_l, -(x_r - p_r))
