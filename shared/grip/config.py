"""Configuration of the grip-width QP step (robot world frame, metres)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.errors import ConfigError

Vec3 = tuple[float, float, float]
SOLVERS = ("CLARABEL", "OSQP")


def _check_box(name: str, lower: Vec3, upper: Vec3) -> None:
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    if lo.shape != (3,) or hi.shape != (3,) or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise ConfigError(f"{name} box bounds must be 3 finite numbers each, got {lower}, {upper}")
    if np.any(lo >= hi):
        raise ConfigError(f"{name} box needs lower < upper on every axis, got {lower}, {upper}")


@dataclass(frozen=True)
class GripConfig:
    """Safety limits and solver choice of the grip step.

    Boxes are per hand, where each hand may go (default: in front of the torso, each
    hand allowed to cross the midline by 0.35 m). ``step_max_m`` bounds every
    coordinate's change per cycle (inf-norm). ``z_min_m`` keeps both hands above
    e.g. a table. ``max_rotation_rad`` caps how far the grip vector turns per cycle;
    it is further capped so the step bound can always follow the turn (see
    docs/robot.md), which keeps a sudden change of predicted direction from making
    the QP infeasible for ever. ``direct_solve`` (Clarabel only) solves the compiled
    problem's canonical data without cvxpy's per-call work; same answer, ~10x faster.
    """

    left_lower_m: Vec3 = (0.15, -0.35, 0.3)
    left_upper_m: Vec3 = (0.9, 0.8, 1.6)
    right_lower_m: Vec3 = (0.15, -0.8, 0.3)
    right_upper_m: Vec3 = (0.9, 0.35, 1.6)
    step_max_m: float = 0.03
    z_min_m: float = 0.5
    max_rotation_rad: float = 0.2
    solver: str = "CLARABEL"
    feasibility_tol_m: float = 1e-6
    closed_form_fast_path: bool = True
    direct_solve: bool = True

    def __post_init__(self) -> None:
        _check_box("left", self.left_lower_m, self.left_upper_m)
        _check_box("right", self.right_lower_m, self.right_upper_m)
        for name in ("step_max_m", "max_rotation_rad", "feasibility_tol_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"{name}={value} must be finite and > 0")
        if not math.isfinite(self.z_min_m):
            raise ConfigError(f"z_min_m={self.z_min_m} must be finite")
        if self.solver not in SOLVERS:
            raise ConfigError(f"solver={self.solver!r}; valid: {', '.join(SOLVERS)}")
