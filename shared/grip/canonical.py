"""Solve a compiled DPP cvxpy problem from its canonical data, without cvxpy per cycle.

Why: ``problem.solve`` spends ~1.4 ms per grip cycle in cvxpy itself (parameter
checks, re-applying the parameter tensors, building a solver, inverting the
solution) around a Clarabel solve that takes a fraction of that. The problem stays
the model definition: ``get_problem_data`` compiles it once, and since a DPP problem's
canonical data (P, q, A, b of ``min 1/2 x'Px + q'x  s.t.  Ax + s = b, s in K``) is
affine in its parameters, probing the compiled program with unit parameter vectors
recovers that affine map exactly. Each cycle is then one small matrix product, an
in-place data update of one long-lived Clarabel solver, and its solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import clarabel
import cvxpy as cp
import numpy as np
import scipy.sparse as sp
from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL, dims_to_solver_cones

from shared.errors import SolverError


@dataclass(frozen=True)
class _AffineMap:
    """vector(theta) = offset + gain @ theta."""

    offset: np.ndarray
    gain: np.ndarray

    def __call__(self, theta: np.ndarray) -> np.ndarray:
        return self.offset + self.gain @ theta

    @property
    def constant(self) -> bool:
        return not np.any(self.gain)


class CanonicalSolver:
    """A DPP cvxpy problem solved by Clarabel on its canonical data, parameters given as arrays."""

    def __init__(self, problem: cp.Problem) -> None:
        if not problem.is_dpp():
            raise SolverError("CanonicalSolver needs a DPP problem (affine in its parameters)")
        data, _, _ = problem.get_problem_data(cp.CLARABEL)
        self._program = data[cp.settings.PARAM_PROB]
        self._param_cols = {p.id: (self._program.param_id_to_col[p.id], p.size) for p in self._program.parameters}
        self._var_cols = dict(self._program.var_id_to_col)
        self._theta = np.zeros(self._program.total_param_size)
        P0, q0, A0, b0 = self._canonical(self._theta)
        probes = [self._canonical(e) for e in np.eye(len(self._theta))]
        self._P = _affine(P0.data, [p[0].data for p in probes])
        self._q = _affine(q0, [p[1] for p in probes])
        self._A = _affine(A0.data, [p[2].data for p in probes])
        self._b = _affine(b0, [p[3] for p in probes])
        self._P_pattern, self._A_pattern = P0, A0
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False  # keeps in-place data updates allowed
        self._solver = clarabel.DefaultSolver(P0, q0, A0, b0, dims_to_solver_cones(data[cp.settings.DIMS]), settings)

    def _canonical(self, theta: np.ndarray) -> tuple[sp.csc_array, np.ndarray, sp.csc_array, np.ndarray]:
        """Solver-form (upper-triangular P, q, A, b) at parameter vector ``theta``, fixed sparsity."""
        values = {pid: theta[col : col + size] for pid, (col, size) in self._param_cols.items()}
        P, q, _, A, b = self._program.apply_parameters(values, keep_zeros=True, quad_obj=True)
        P = sp.csc_array(sp.triu(P, format="csc"))
        A = sp.csc_array(-A)  # cvxpy: A x + b in K; Clarabel: b - A x in K
        for matrix in (P, A):
            matrix.sort_indices()
        return P, np.asarray(q, float), A, np.asarray(b, float)

    def solve(self, values: dict[cp.Parameter, np.ndarray | float]) -> tuple[dict[cp.Variable, np.ndarray], str]:
        """Solve with these parameter values (every parameter of the problem); returns the
        variables' values (empty unless solved) and cvxpy's name of the solver status."""
        for param, value in values.items():
            col, size = self._param_cols[param.id]
            self._theta[col : col + size] = np.ravel(value, order="F")
        theta = self._theta
        update: dict[str, object] = {"q": self._q(theta), "b": self._b(theta)}
        if not self._P.constant:
            update["P"] = _with_data(self._P_pattern, self._P(theta))
        if not self._A.constant:
            update["A"] = _with_data(self._A_pattern, self._A(theta))
        self._solver.update(**update)
        solution = self._solver.solve()
        status = CLARABEL.STATUS_MAP.get(str(solution.status), cp.SOLVER_ERROR)
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return {}, status
        x = np.asarray(solution.x)
        return {var: x[self._var_cols[var.id] : self._var_cols[var.id] + var.size] for var in self._variables()}, status

    def _variables(self) -> list[cp.Variable]:
        return [var for var in self._program.variables if var.id in self._var_cols]


def _affine(offset: np.ndarray, probed: list[np.ndarray]) -> _AffineMap:
    columns = [np.asarray(p, float) - offset for p in probed]
    gain = np.stack(columns, axis=1) if columns else np.zeros((len(offset), 0))
    return _AffineMap(np.asarray(offset, float).copy(), gain)


def _with_data(pattern: sp.csc_array, data: np.ndarray) -> sp.csc_array:
    return sp.csc_array((data, pattern.indices, pattern.indptr), shape=pattern.shape)
