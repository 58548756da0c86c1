"""The grip step object: predicted hands in, width-preserving safe hands out.

Strict because it steers the robot: anything that cannot be solved safely (NaN
input, infeasible limits, solver failure) holds the last safe hands and says why
in ``status``; it never raises on input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from shared.errors import SolverError
from shared.grip.config import GripConfig
from shared.grip.constraints import GripConstraint, MinHeight, StepBound, WorkspaceBox
from shared.grip.grip_vector import closed_form_hands, next_grip_vector
from shared.grip.qp import GripQp


class GripStatus(StrEnum):
    """How a cycle's output was obtained."""

    CLOSED_FORM = "closed_form"
    QP = "qp"
    QP_KEPT_GRIP = "qp_kept_grip"
    HELD_INFEASIBLE = "held_infeasible"
    HELD_INVALID = "held_invalid"
    HELD_SOLVER = "held_solver_error"


@dataclass(frozen=True)
class GripResult:
    """Commanded hands (m, world frame), grip vector g_i, status, width error |‖x_l-x_r‖-‖g_0‖|."""

    left: np.ndarray
    right: np.ndarray
    grip: np.ndarray
    status: str
    width_error_m: float
    solver_status: str = ""

    @property
    def held(self) -> bool:
        return self.status.startswith("held")


def _as_vec3(value: object) -> np.ndarray | None:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return arr if arr.shape == (3,) and np.isfinite(arr).all() else None


class GripStep:
    """Stateful grip stage (one per handover): ``reset`` then ``step`` every cycle."""

    def __init__(self, config: GripConfig = GripConfig()) -> None:
        self.config = config
        self.constraints: list[GripConstraint] = [
            WorkspaceBox((np.array(config.left_lower_m), np.array(config.left_upper_m)),
                         (np.array(config.right_lower_m), np.array(config.right_upper_m))),
            StepBound(config.step_max_m),
            MinHeight(config.z_min_m),
        ]
        self.qp = GripQp(self.constraints, config.solver, direct=config.direct_solve)
        self._left: np.ndarray | None = None
        self._right: np.ndarray | None = None
        self._grip = np.zeros(3)
        self._width_m = 0.0
        self._last_solver_status = ""

    def reset(self, left0: np.ndarray, right0: np.ndarray) -> None:
        """Start a handover from the current hands: x^opt_0 = x^pred_0, g_0 = left0 - right0."""
        left, right = _as_vec3(left0), _as_vec3(right0)
        if left is None or right is None:
            raise SolverError(f"GripStep.reset needs two finite 3-vectors, got {left0!r}, {right0!r}")
        self._left, self._right = left, right
        self._grip = left - right
        self._width_m = float(np.linalg.norm(self._grip))

    def _max_rotation_rad(self) -> float:
        """Turn per cycle the step bound can follow: |Δg|_2 = 2|g|sin(θ/2) ≤ 2·step_max."""
        if self._width_m <= 2.0 * self.config.step_max_m:
            return self.config.max_rotation_rad
        return min(self.config.max_rotation_rad, 2.0 * math.asin(self.config.step_max_m / self._width_m))

    def _result(self, left: np.ndarray, right: np.ndarray, status: GripStatus, solver_status: str = "") -> GripResult:
        width_error = abs(math.dist(left, right) - self._width_m)
        return GripResult(left.copy(), right.copy(), self._grip.copy(), str(status), width_error, solver_status)

    def _violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        return max(c.violation_m(left, right) for c in self.constraints)

    def _solve(
        self, p_left: np.ndarray, p_right: np.ndarray, grip: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, GripStatus, str] | None:
        """Closed form when it satisfies every inequality, else the QP; None if infeasible."""
        left, right = closed_form_hands(p_left, p_right, grip)
        if self.config.closed_form_fast_path and self._violation_m(left, right) <= self.config.feasibility_tol_m:
            return left, right, GripStatus.CLOSED_FORM, ""
        solution = self.qp.solve(p_left, p_right, grip)
        # Re-centre on g exactly: solver residuals would otherwise leak into the width.
        left, right = closed_form_hands(solution.left, solution.right, grip)
        if not np.all(np.isfinite(left)) or self._violation_m(left, right) > self.config.feasibility_tol_m:
            self._last_solver_status = solution.status
            return None
        return left, right, GripStatus.QP, solution.status

    def step(self, pred_left: object, pred_right: object) -> GripResult:
        """One cycle: g_i from the prediction, then closed form or QP, else fall back.

        Fallbacks, in order: keep g_{i-1} (a turn the step bound cannot follow next to
        a box wall; translation alone stays feasible), then hold the last safe hands.
        """
        if self._left is None or self._right is None:
            raise SolverError("GripStep.step called before reset(left0, right0)")
        prev_left, prev_right = self._left, self._right
        p_left, p_right = _as_vec3(pred_left), _as_vec3(pred_right)
        if p_left is None or p_right is None:
            return self._result(prev_left, prev_right, GripStatus.HELD_INVALID)
        for constraint in self.constraints:
            constraint.update(prev_left, prev_right)
        grip_prev = self._grip
        grip_new = next_grip_vector(grip_prev, prev_left - prev_right, p_left - p_right, self._max_rotation_rad())
        self._last_solver_status = ""
        for grip, kept in ((grip_new, False), (grip_prev, True)):
            solved = self._solve(p_left, p_right, grip)
            if solved is not None:
                left, right, status, solver_status = solved
                self._grip, self._left, self._right = grip, left, right
                return self._result(left, right, GripStatus.QP_KEPT_GRIP if kept else status, solver_status)
        held = GripStatus.HELD_SOLVER if "solver_error" in self._last_solver_status else GripStatus.HELD_INFEASIBLE
        return self._result(prev_left, prev_right, held, self._last_solver_status)
