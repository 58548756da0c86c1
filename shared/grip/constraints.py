"""Safety inequalities of the grip QP as small plug-in objects.

Each constraint yields cvxpy constraints over the two hand variables (built once,
with cvxpy Parameters so the problem stays DPP and compiles once), can refresh its
numbers each cycle, and measures its own violation on a candidate solution, which
is how the closed-form fast path decides whether it may skip the QP. The numbers
live in plain arrays and reach the Parameters only through ``parameter_values`` when
a QP is solved: setting a cvxpy Parameter costs more than the whole fast path.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import cvxpy as cp
import numpy as np


class GripConstraint(ABC):
    """One family of inequalities on (x_left, x_right)."""

    @abstractmethod
    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        """The cvxpy constraints; called once when the problem is built."""

    @abstractmethod
    def violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        """Largest violation in metres (<= 0 when satisfied)."""

    @abstractmethod
    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        """The current value of each Parameter ``build`` used."""

    def update(self, prev_left: np.ndarray, prev_right: np.ndarray) -> None:
        """Refresh per-cycle numbers from the previous commanded hands."""


class WorkspaceBox(GripConstraint):
    """Each hand stays inside its own axis-aligned box."""

    def __init__(self, left_box: tuple[np.ndarray, np.ndarray], right_box: tuple[np.ndarray, np.ndarray]) -> None:
        self._boxes = [(np.asarray(lo, float), np.asarray(hi, float)) for lo, hi in (left_box, right_box)]
        self._bounds = [
            (cp.Parameter(3, name=f"{side}_lower_m", value=lo), cp.Parameter(3, name=f"{side}_upper_m", value=hi))
            for side, (lo, hi) in zip(("left", "right"), self._boxes)
        ]

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [c for x, (lo, hi) in zip((left, right), self._bounds) for c in (x >= lo, x <= hi)]

    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        return {p: v for params, values in zip(self._bounds, self._boxes) for p, v in zip(params, values)}

    def violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        return max(float(np.max(np.maximum(lo - x, x - hi))) for x, (lo, hi) in zip((left, right), self._boxes))


class StepBound(GripConstraint):
    """|x - x_prev|_inf <= step_max for each hand: bounded speed per cycle."""

    def __init__(self, step_max_m: float) -> None:
        self._step_m = float(step_max_m)
        self._prev_m = [np.zeros(3), np.zeros(3)]
        self._step = cp.Parameter(nonneg=True, name="step_max_m", value=self._step_m)
        self._prev = [cp.Parameter(3, name=f"{side}_prev_m", value=np.zeros(3)) for side in ("left", "right")]

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [c for x, p in zip((left, right), self._prev) for c in (x - p <= self._step, p - x <= self._step)]

    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        return {self._step: self._step_m, self._prev[0]: self._prev_m[0], self._prev[1]: self._prev_m[1]}

    def update(self, prev_left: np.ndarray, prev_right: np.ndarray) -> None:
        self._prev_m = [np.asarray(prev_left, float), np.asarray(prev_right, float)]

    def violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        return max(float(np.max(np.abs(x - p))) for x, p in zip((left, right), self._prev_m)) - self._step_m


class MinHeight(GripConstraint):
    """z >= z_min for both hands."""

    def __init__(self, z_min_m: float) -> None:
        self._z_min_m = float(z_min_m)
        self._z_min = cp.Parameter(name="z_min_m", value=self._z_min_m)

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [left[2] >= self._z_min, right[2] >= self._z_min]

    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        return {self._z_min: self._z_min_m}

    def violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        return self._z_min_m - min(float(left[2]), float(right[2]))
