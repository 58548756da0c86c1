"""Last-line guarantees on the IK output, independent of how the solver did.

The solver already has joint, velocity and collision constraints, but they are
linearised and solved to a tolerance; what leaves the IK must satisfy them exactly.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def intersect_bounds(
    lo: np.ndarray, hi: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per joint, [lo, hi] ∩ [lower, upper]; where they do not meet, [lo, hi] wins.

    In that case the result is the single point of [lo, hi] nearest [lower, upper],
    so a bound of higher priority is never broken to honour a lower one.
    """
    new_lo, new_hi = np.maximum(lo, lower), np.minimum(hi, upper)
    empty = new_lo > new_hi
    new_lo = np.where(empty, np.clip(lower, lo, hi), new_lo)
    new_hi = np.where(empty, np.clip(upper, lo, hi), new_hi)
    return new_lo, new_hi


def command_bounds(
    q_from: np.ndarray, max_step: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Box every commanded q must lie in: within ``max_step`` of ``q_from`` (the previous
    command, or the measured q when there is none), then within the joint limits.

    Only when ``q_from`` lies outside the limits by more than a step does the step bound
    win, and q moves back toward the range at full speed (a jump is never commanded).
    """
    return intersect_bounds(q_from - max_step, q_from + max_step, lower, upper)


def scaled_into_bounds(q_from: np.ndarray, q_to: np.ndarray, lower: np.ndarray,
                       upper: np.ndarray) -> np.ndarray:
    """The longest part of the step ``q_from`` -> ``q_to`` inside the box [lower, upper],
    all joints scaled alike: clipping joints one by one would bend the step and move the two
    hands apart from each other (a held object is strained); scaling keeps its direction.
    ``q_from`` is first brought into the box, so the result always lies in it."""
    start = np.clip(q_from, lower, upper)
    step = q_to - start
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(step > 0, (upper - start) / step, np.where(step < 0, (lower - start) / step, np.inf))
    scale = float(min(1.0, np.min(room))) if room.size else 1.0
    return np.clip(start + max(scale, 0.0) * step, lower, upper)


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
