"""The paper's grip-width vector update g_i = T_i g_{i-1}.

T_i is the rotation that takes the previous *optimised* hand difference
(x_left - x_right at i-1) onto the direction of the current *predicted* difference.
A rotation cannot also change length, so |g_i| = |g_0| for ever: the object is
neither stretched nor crushed. Among all such rotations we use the minimal one
(axis = a x b, Rodrigues), optionally capped in angle.
"""

from __future__ import annotations

import numpy as np

_EPS = 1e-12


def _unit(v: np.ndarray) -> np.ndarray | None:
    norm = float(np.linalg.norm(v))
    return v / norm if norm > _EPS else None


def _any_perpendicular(u: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to unit ``u`` (deterministic)."""
    helper = np.eye(3)[int(np.argmin(np.abs(u)))]
    perp = np.cross(u, helper)
    return perp / np.linalg.norm(perp)


def axis_angle_matrix(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rodrigues' formula for a unit ``axis``."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1.0 - np.cos(angle_rad)) * (k @ k)


def minimal_rotation(
    from_vec: np.ndarray, to_vec: np.ndarray, max_angle_rad: float = np.pi
) -> np.ndarray:
    """Smallest rotation turning ``from_vec``'s direction toward ``to_vec``'s.

    Degenerate cases: a zero-length input gives the identity (no direction to
    follow); antiparallel vectors turn about a deterministic perpendicular axis.
    The angle is capped at ``max_angle_rad`` (the result then points part-way).
    """
    a, b = _unit(np.asarray(from_vec, float)), _unit(np.asarray(to_vec, float))
    if a is None or b is None:
        return np.eye(3)
    cross = np.cross(a, b)
    sin_angle, cos_angle = float(np.linalg.norm(cross)), float(np.dot(a, b))
    angle = float(np.arctan2(sin_angle, cos_angle))
    if angle < _EPS:
        return np.eye(3)
    axis = cross / sin_angle if sin_angle > 1e-9 else _any_perpendicular(a)
    return axis_angle_matrix(axis, min(angle, max_angle_rad))


def next_grip_vector(
    grip_prev: np.ndarray,
    optimised_diff_prev: np.ndarray,
    predicted_diff: np.ndarray,
    max_angle_rad: float = np.pi,
) -> np.ndarray:
    """g_i = T_i g_{i-1}, with T_i the minimal rotation optimised_diff_prev -> predicted_diff."""
    rotation = minimal_rotation(optimised_diff_prev, predicted_diff, max_angle_rad)
    return rotation @ np.asarray(grip_prev, float)


def closed_form_hands(
    pred_left: np.ndarray, pred_right: np.ndarray, grip: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact minimiser of |x_l - p_l|^2 + |x_r - p_r|^2 s.t. x_l - x_r = g.

    Substituting x_l = m + g/2, x_r = m - g/2 leaves |m - mean(p)|^2 plus a
    constant, so the midpoint shifts to the predicted midpoint and the hands sit
    at +-g/2 around it.
    """
    mid = 0.5 * (np.asarray(pred_left, float) + np.asarray(pred_right, float))
    half = 0.5 * np.asarray(grip, float)
    return mid + half, mid - half
