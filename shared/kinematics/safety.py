"""Last-line guarantees on the IK output, independent of how the solver did.

The solver already has joint, velocity and collision constraints, but they are
linearised and solved to a tolerance; what leaves the IK must satisfy them exactly.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def clamp_joint_step(
    q_target: np.ndarray, q_from: np.ndarray, lower: np.ndarray, upper: np.ndarray, max_step: np.ndarray
) -> np.ndarray:
    """Nearest q to ``q_target`` within limits and within ``max_step`` of ``q_from``.

    If ``q_from`` lies outside the limits by more than a step, the velocity bound
    wins (a jump is never commanded) and q moves back toward the range at full speed.
    """
    lo = np.maximum(lower, q_from - max_step)
    hi = np.minimum(upper, q_from + max_step)
    empty = lo > hi
    lo = np.where(empty, np.clip(lower, q_from - max_step, q_from + max_step), lo)
    hi = np.where(empty, np.clip(upper, q_from - max_step, q_from + max_step), hi)
    return np.clip(q_target, lo, hi)


def back_off_to_clearance(
    q_from: np.ndarray,
    q_to: np.ndarray,
    clearance_m: Callable[[np.ndarray], float],
    margin_m: float,
    halvings: int = 6,
) -> tuple[np.ndarray, float]:
    """Shorten the step q_from -> q_to until ``clearance_m`` >= margin.

    Returns the longest tried step that keeps the margin (or, when even the start
    violates it, the candidate with the largest clearance) and its clearance.
    """
    best_q, best_d = q_to, clearance_m(q_to)
    if best_d >= margin_m:
        return best_q, best_d
    alpha = 1.0
    for _ in range(halvings):
        alpha *= 0.5
        q = q_from + alpha * (q_to - q_from)
        d = clearance_m(q)
        if d >= margin_m:
            return q, d
        if d > best_d:
            best_q, best_d = q, d
    d_from = clearance_m(q_from)
    return (q_from, d_from) if d_from >= best_d else (best_q, best_d)
