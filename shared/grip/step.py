"""The grip step object: predicted hands in, width-preserving safe hands out.

Strict because it steers the robot: anything that cannot be solved safely (NaN
input, infeasible limits, solver failure) holds the last safe hands and says why
in ``status``; it never raises on input.

Hands and the grip vector are kept as plain floats between cycles: the fast path
(closed form, then every inequality checked) is a few dozen float operations on
3-vectors, where each numpy call would cost more than the arithmetic. Arrays are
made for the QP and for the result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from shared.errors import SolverError
from shared.grip.config import GripConfig
from shared.grip.constraints import GripConstraint, Hand, MinHeight, StepBound, WorkspaceBox
from shared.grip.grip_vector import closed_form_floats, rotated_grip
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


def _as_vec3(value: object) -> list[float] | None:
    """``value`` as three finite floats, else None."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    if arr.shape != (3,):
        return None
    floats = arr.tolist()
    return floats if all(map(math.isfinite, floats)) else None


def _difference(a: Hand, b: Hand) -> list[float]:
    return [x - y for x, y in zip(a, b)]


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
        self._left: Hand | None = None
        self._right: Hand | None = None
        self._grip: Hand = (0.0, 0.0, 0.0)
        self._width_m = 0.0
        self._last_solver_status = ""

    def reset(self, left0: np.ndarray, right0: np.ndarray) -> None:
        """Start a handover from the current hands: x^opt_0 = x^pred_0, g_0 = left0 - right0."""
        left, right = _as_vec3(left0), _as_vec3(right0)
        if left is None or right is None:
            raise SolverError(f"GripStep.reset needs two finite 3-vectors, got {left0!r}, {right0!r}")
        self._left, self._right = left, right
        grip = np.array(left) - np.array(right)
        self._grip = grip.tolist()
        self._width_m = float(np.linalg.norm(grip))

    def _max_rotation_rad(self) -> float:
        """Turn per cycle the step bound can follow: |Δg|_2 = 2|g|sin(θ/2) ≤ 2·step_max."""
        if self._width_m <= 2.0 * self.config.step_max_m:
            return self.config.max_rotation_rad
        return min(self.config.max_rotation_rad, 2.0 * math.asin(self.config.step_max_m / self._width_m))

    def _result(self, left: Hand, right: Hand, status: GripStatus, solver_status: str = "") -> GripResult:
        width_error = abs(math.dist(left, right) - self._width_m)
        return GripResult(np.array(left), np.array(right), np.array(self._grip), str(status), width_error, solver_status)

    def _violation_m(self, left: Hand, right: Hand) -> float:
        return max([c.violation_m(left, right) for c in self.constraints])

    def _solve(self, p_left: Hand, p_right: Hand, grip: Hand) -> tuple[Hand, Hand, GripStatus, str] | None:
        """Closed form when it satisfies every inequality, else the QP; None if infeasible."""
        left, right = closed_form_floats(p_left, p_right, grip)
        if self.config.closed_form_fast_path and self._violation_m(left, right) <= self.config.feasibility_tol_m:
            return left, right, GripStatus.CLOSED_FORM, ""
        solution = self.qp.solve(np.array(p_left), np.array(p_right), np.array(grip))
        # Re-centre on g exactly: solver residuals would otherwise leak into the width.
        left, right = closed_form_floats(solution.left.tolist(), solution.right.tolist(), grip)
        if not all(map(math.isfinite, left + right)) or self._violation_m(left, right) > self.config.feasibility_tol_m:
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
        grip_new = rotated_grip(grip_prev, _difference(prev_left, prev_right), _difference(p_left, p_right),
                                self._max_rotation_rad())
        self._last_solver_status = ""
        for grip, kept in ((grip_new, False), (grip_prev, True)):
            solved = self._solve(p_left, p_right, grip)
            if solved is not None:
                left, right, status, solver_status = solved
                self._grip, self._left, self._right = grip, left, right
                return self._result(left, right, GripStatus.QP_KEPT_GRIP if kept else status, solver_status)
        held = GripStatus.HELD_SOLVER if "solver_error" in self._last_solver_status else GripStatus.HELD_INFEASIBLE
        return self._result(prev_left, prev_right, held, self._last_solver_status)
