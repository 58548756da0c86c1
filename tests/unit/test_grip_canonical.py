"""The grip QP solved from its canonical data gives cvxpy's own answer (same model, same solver)."""

from __future__ import annotations

import numpy as np
import pytest

from shared.grip import GripConfig
from shared.grip.qp import GripQp
from shared.grip.step import GripStep

LEFT0 = np.array([0.40, 0.18, 0.95])
RIGHT0 = np.array([0.40, -0.18, 0.95])


def _solve_both(step: GripStep, pred_left: np.ndarray, pred_right: np.ndarray, grip: np.ndarray):  # type: ignore[no-untyped-def]
    """(canonical, cvxpy) solutions of the very same QP instance: one model, two solve paths."""
    reference_qp = GripQp(step.constraints, "CLARABEL", direct=False)
    return step.qp.solve(pred_left, pred_right, grip), reference_qp.solve(pred_left, pred_right, grip)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_canonical_solution_equals_cvxpy_when_bounds_bind(seed: int) -> None:
    rng = np.random.default_rng(seed)
    step = GripStep(GripConfig(step_max_m=0.01, z_min_m=0.93, left_upper_m=(0.45, 0.8, 1.6)))
    assert step.qp.direct
    binding = 0
    for _ in range(40):
        prev_left, prev_right = LEFT0 + rng.normal(0, 0.01, 3), RIGHT0 + rng.normal(0, 0.01, 3)
        for constraint in step.constraints:
            constraint.update(prev_left, prev_right)
        pred_left, pred_right = prev_left + rng.normal(0, 0.05, 3), prev_right + rng.normal(0, 0.05, 3)
        grip = prev_left - prev_right
        canonical, reference = _solve_both(step, pred_left, pred_right, grip)
        assert canonical.status == reference.status
        if reference.status == "optimal":
            np.testing.assert_allclose(canonical.left, reference.left, atol=1e-6)
            np.testing.assert_allclose(canonical.right, reference.right, atol=1e-6)
            mid = 0.5 * (pred_left + pred_right)
            binding += int(np.max(np.abs(reference.left - (mid + 0.5 * grip))) > 1e-4)  # not the closed form
    assert binding >= 20


def test_canonical_reports_infeasible_like_cvxpy() -> None:
    step = GripStep(GripConfig(step_max_m=0.01))
    for constraint in step.constraints:
        constraint.update(LEFT0, RIGHT0)
    wide = np.array([0.0, 0.9, 0.0])  # the step bound cannot widen the grip by 54 cm in one cycle
    canonical, reference = _solve_both(step, LEFT0, RIGHT0, wide)
    assert reference.status.startswith("infeasible")
    assert canonical.status == reference.status
    assert not np.any(np.isfinite(canonical.left))


def test_direct_solve_off_goes_through_cvxpy() -> None:
    assert not GripStep(GripConfig(direct_solve=False)).qp.direct
    assert not GripStep(GripConfig(solver="OSQP")).qp.direct
