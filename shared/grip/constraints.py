"""Safety inequalities of the grip QP as small plug-in objects.

Each constraint yields cvxpy constraints over the two hand variables (built once,
with cvxpy Parameters so the problem stays DPP and compiles once), can refresh its
parameters each cycle, and measures its own violation on a candidate solution, which
is how the closed-form fast path decides whether it may skip the QP.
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

    def update(self, prev_left: np.ndarray, prev_right: np.ndarray) -> None:
        """Refresh per-cycle parameters from the previous commanded hands."""


class WorkspaceBox(GripConstraint):
    """Each hand stays inside its own axis-aligned box."""

    def __init__(self, left_box: tuple[np.ndarray, np.ndarray], right_box: tuple[np.ndarray, np.ndarray]) -> None:
        self._bounds = [
            (cp.Parameter(3, name=f"{side}_lower_m", value=np.asarray(lo, float)),
             cp.Parameter(3, name=f"{side}_upper_m", value=np.asarray(hi, float)))
            for side, (lo, hi) in (("left", left_box), ("right", right_box))
        ]

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [c for x, (lo, hi) in zip((left, right), self._bounds) for c in (x >= lo, x <= hi)]

    def violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        return max(
            float(np.max(np.maximum(lo.value - x, x - hi.value)))
            for x, (lo, hi) in zip((left, right), self._bounds)
        )


class StepBound(GripConstraint):
    """|x - x_prev|_inf <= step_max for each hand: bounded speed per cycle."""

    def __init__(self, step_max_m: float) -> None:
        self._step = cp.Parameter(nonneg=True, name="step_max_m", value=float(step_max_m))
        self._prev = [cp.Parameter(3, name=f"{side}_prev_m", value=np.zeros(3)) for side in ("left", "right")]

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [c for x, p in zip((left, right), self._prev) for c in (x - p <= self._step, p - x <= self._step)]

    def update(self, prev_left: np.ndarray, prev_right: np.ndarray) -> None:
        self._prev[0].value = np.asarray(prev_left, float)
        self._prev[1].value = np.asarray(prev_right, float)

    def violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        return max(
            float(np.max(np.abs(x - p.value))) - float(self._step.value) for x, p in zip((left, right), self._prev)
        )


class MinHeight(GripConstraint):
    """z >= z_min for both hands."""

    def __init__(self, z_min_m: float) -> None:
        self._z_min = cp.Parameter(name="z_min_m", value=float(z_min_m))

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [left[2] >= self._z_min, right[2] >= self._z_min]

    def violation_m(self, left: np.ndarray, right: np.ndarray) -> float:
        return float(self._z_min.value) - min(float(left[2]), float(right[2]))
