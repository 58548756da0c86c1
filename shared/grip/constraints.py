"""Safety inequalities of the grip QP as small plug-in objects.

Each constraint yields cvxpy constraints over the two hand variables (built once,
with cvxpy Parameters so the problem stays DPP and compiles once), can refresh its
numbers each cycle, and measures its own violation on a candidate solution, which
is how the closed-form fast path decides whether it may skip the QP. The numbers
live in plain arrays and reach the Parameters only through ``parameter_values`` when
a QP is solved: setting a cvxpy Parameter costs more than the whole fast path. Hands
are given to ``update`` and ``violation_m`` as three floats each (lists, tuples or
arrays): on 3-vectors plain float arithmetic costs a fraction of numpy's per-call
overhead, and the fast path asks every cycle.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import operator
from collections.abc import Sequence

import cvxpy as cp
import numpy as np

Hand = Sequence[float]
"""A hand position (x, y, z), metres."""


class GripConstraint(ABC):
    """One family of inequalities on (x_left, x_right)."""

    @abstractmethod
    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        """The cvxpy constraints; called once when the problem is built."""

    @abstractmethod
    def violation_m(self, left: Hand, right: Hand) -> float:
        """Largest violation in metres (<= 0 when satisfied) of finite hands."""

    @abstractmethod
    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        """The current value of each Parameter ``build`` used."""

    def update(self, prev_left: Hand, prev_right: Hand) -> None:
        """Refresh per-cycle numbers from the previous commanded hands."""


class WorkspaceBox(GripConstraint):
    """Each hand stays inside its own axis-aligned box."""

    def __init__(self, left_box: tuple[np.ndarray, np.ndarray], right_box: tuple[np.ndarray, np.ndarray]) -> None:
        self._boxes = [(np.asarray(lo, float), np.asarray(hi, float)) for lo, hi in (left_box, right_box)]
        self._lower_m = [x for lo, _ in self._boxes for x in lo.tolist()]  # left xyz then right xyz
        self._upper_m = [x for _, hi in self._boxes for x in hi.tolist()]
        self._bounds = [
            (cp.Parameter(3, name=f"{side}_lower_m", value=lo), cp.Parameter(3, name=f"{side}_upper_m", value=hi))
            for side, (lo, hi) in zip(("left", "right"), self._boxes)
        ]

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [c for x, (lo, hi) in zip((left, right), self._bounds) for c in (x >= lo, x <= hi)]

    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        return {p: v for params, values in zip(self._bounds, self._boxes) for p, v in zip(params, values)}

    def violation_m(self, left: Hand, right: Hand) -> float:
        hands = (*left, *right)
        return max(map(max, map(operator.sub, self._lower_m, hands), map(operator.sub, hands, self._upper_m)))


class StepBound(GripConstraint):
    """|x - x_prev|_inf <= step_max for each hand: bounded speed per cycle."""

    def __init__(self, step_max_m: float) -> None:
        self._step_m = float(step_max_m)
        self._prev_m: list[Hand] = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
        self._step = cp.Parameter(nonneg=True, name="step_max_m", value=self._step_m)
        self._prev = [cp.Parameter(3, name=f"{side}_prev_m", value=np.zeros(3)) for side in ("left", "right")]

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [c for x, p in zip((left, right), self._prev) for c in (x - p <= self._step, p - x <= self._step)]

    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        return {self._step: self._step_m, self._prev[0]: np.array(self._prev_m[0], float),
                self._prev[1]: np.array(self._prev_m[1], float)}

    def update(self, prev_left: Hand, prev_right: Hand) -> None:
        self._prev_m = [prev_left, prev_right]

    def violation_m(self, left: Hand, right: Hand) -> float:
        return max(map(abs, map(operator.sub, (*left, *right), (*self._prev_m[0], *self._prev_m[1])))) - self._step_m


class MinHeight(GripConstraint):
    """z >= z_min for both hands."""

    def __init__(self, z_min_m: float) -> None:
        self._z_min_m = float(z_min_m)
        self._z_min = cp.Parameter(name="z_min_m", value=self._z_min_m)

    def build(self, left: cp.Variable, right: cp.Variable) -> list[cp.Constraint]:
        return [left[2] >= self._z_min, right[2] >= self._z_min]

    def parameter_values(self) -> dict[cp.Parameter, np.ndarray | float]:
        return {self._z_min: self._z_min_m}

    def violation_m(self, left: Hand, right: Hand) -> float:
        return self._z_min_m - min(float(left[2]), float(right[2]))
