"""The paper's grip QP, built once as a parametrised (DPP) cvxpy problem.

    minimise   |x_l - p_l|^2 + |x_r - p_r|^2
    subject to x_l - x_r = g            (grip-width vector, paper eqs. for g_x, g_y, g_z)
               safety inequalities      (GripConstraint objects)

Predictions, grip vector, box bounds and previous hands are cvxpy Parameters, so
cvxpy canonicalises once and each cycle only rewrites numbers. With ``direct`` (and
Clarabel) the cycle bypasses cvxpy: ``CanonicalSolver`` solves the compiled problem's
canonical data, which gives cvxpy's own answer at a tenth of the cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from shared.errors import SolverError
from shared.grip.canonical import CanonicalSolver
from shared.grip.constraints import GripConstraint

_ACCEPTED = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
_SOLVER_OPTIONS: dict[str, dict[str, object]] = {
    "CLARABEL": {},
    "OSQP": {"eps_abs": 1e-9, "eps_rel": 1e-9, "polishing": True, "max_iter": 20000},
}


@dataclass(frozen=True)
class QpSolution:
    """Solver outcome: hands (m) when solved, and the cvxpy status string."""

    left: np.ndarray
    right: np.ndarray
    status: str


class GripQp:
    """Compiled grip QP over the given constraints."""

    def __init__(self, constraints: list[GripConstraint], solver: str = "CLARABEL", *, direct: bool = True) -> None:
        """``direct``: solve through the canonical data (Clarabel only; other solvers go through cvxpy)."""
        if solver not in _SOLVER_OPTIONS:
            raise SolverError(f"unknown QP solver {solver!r}; valid: {', '.join(_SOLVER_OPTIONS)}")
        self._solver = solver
        self._constraints = constraints
        self._left = cp.Variable(3, name="left_m")
        self._right = cp.Variable(3, name="right_m")
        self._pred = [cp.Parameter(3, name=f"{s}_pred_m", value=np.zeros(3)) for s in ("left", "right")]
        self._grip = cp.Parameter(3, name="grip_m", value=np.zeros(3))
        objective = cp.sum_squares(self._left - self._pred[0]) + cp.sum_squares(self._right - self._pred[1])
        cons = [self._left - self._right == self._grip]
        for constraint in constraints:
            cons.extend(constraint.build(self._left, self._right))
        self.problem = cp.Problem(cp.Minimize(objective), cons)
        if not self.problem.is_dpp():
            raise SolverError("grip QP is not DPP; a constraint multiplies parameters")
        self._canonical = CanonicalSolver(self.problem) if direct and solver == "CLARABEL" else None

    @property
    def direct(self) -> bool:
        """Whether cycles are solved from the canonical data rather than through cvxpy."""
        return self._canonical is not None

    def solve(self, pred_left: np.ndarray, pred_right: np.ndarray, grip: np.ndarray) -> QpSolution:
        """Solve for one cycle; never raises on solver failure, reports the status."""
        values: dict[cp.Parameter, np.ndarray | float] = {
            self._pred[0]: pred_left, self._pred[1]: pred_right, self._grip: grip
        }
        for constraint in self._constraints:
            values.update(constraint.parameter_values())
        if self._canonical is not None:
            return self._solve_canonical(values)
        for param, value in values.items():
            param.value = value
        try:
            self.problem.solve(solver=self._solver, warm_start=True, **_SOLVER_OPTIONS[self._solver])
        except cp.SolverError as exc:
            return QpSolution(np.full(3, np.nan), np.full(3, np.nan), f"solver_error: {exc}")
        status = str(self.problem.status)
        if status not in _ACCEPTED or self._left.value is None or self._right.value is None:
            return QpSolution(np.full(3, np.nan), np.full(3, np.nan), status)
        return QpSolution(np.array(self._left.value), np.array(self._right.value), status)

    def _solve_canonical(self, values: dict[cp.Parameter, np.ndarray | float]) -> QpSolution:
        try:
            solved, status = self._canonical.solve(values)  # type: ignore[union-attr]
        except Exception as exc:  # noqa: BLE001 - a native solver's failure must hold, not kill, the stage
            return QpSolution(np.full(3, np.nan), np.full(3, np.nan), f"solver_error: {exc}")
        if not solved:
            return QpSolution(np.full(3, np.nan), np.full(3, np.nan), status)
        return QpSolution(solved[self._left].copy(), solved[self._right].copy(), status)
