"""The paper's grip-width vector update g_i = T_i g_{i-1}.

T_i is the rotation that takes the previous *optimised* hand difference
(x_left - x_right at i-1) onto the direction of the current *predicted* difference.
A rotation cannot also change length, so |g_i| = |g_0| for ever: the object is
neither stretched nor crushed. Among all such rotations we use the minimal one
(axis = a x b, Rodrigues), optionally capped in angle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

_EPS = 1e-12


def _any_perpendicular(u: np.ndarray) -> np.ndarray:
    """A unit vector perpendicular to unit ``u`` (deterministic)."""
    helper = np.eye(3)[int(np.argmin(np.abs(u)))]
    perp = np.cross(u, helper)
    return perp / np.linalg.norm(perp)


def axis_angle_matrix(axis: np.ndarray, angle_rad: float) -> np.ndarray:
    """Rodrigues' formula for a unit ``axis``."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1.0 - np.cos(angle_rad)) * (k @ k)


def _minimal_axis_angle(
    from_vec: Sequence[float], to_vec: Sequence[float], max_angle_rad: float
) -> tuple[tuple[float, float, float], float] | None:
    """Unit axis and (capped) angle of the smallest rotation turning ``from_vec``'s
    direction toward ``to_vec``'s; None for the identity. Plain floats: on 3-vectors
    they cost a tenth of numpy's per-call overhead, and this runs every grip cycle."""
    ax, ay, az = map(float, from_vec)
    bx, by, bz = map(float, to_vec)
    norm_a, norm_b = math.sqrt(ax * ax + ay * ay + az * az), math.sqrt(bx * bx + by * by + bz * bz)
    if norm_a <= _EPS or norm_b <= _EPS:
        return None
    ax, ay, az, bx, by, bz = ax / norm_a, ay / norm_a, az / norm_a, bx / norm_b, by / norm_b, bz / norm_b
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    sin_angle, cos_angle = math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz
    angle = math.atan2(sin_angle, cos_angle)
    if angle < _EPS:
        return None
    if sin_angle > 1e-9:
        axis = (cx / sin_angle, cy / sin_angle, cz / sin_angle)
    else:
        px, py, pz = _any_perpendicular(np.array([ax, ay, az]))
        axis = (float(px), float(py), float(pz))
    return axis, min(angle, max_angle_rad)


def minimal_rotation(
    from_vec: np.ndarray, to_vec: np.ndarray, max_angle_rad: float = np.pi
) -> np.ndarray:
    """Smallest rotation turning ``from_vec``'s direction toward ``to_vec``'s.

    Degenerate cases: a zero-length input gives the identity (no direction to
    follow); antiparallel vectors turn about a deterministic perpendicular axis.
    The angle is capped at ``max_angle_rad`` (the result then points part-way).
    """
    found = _minimal_axis_angle(np.asarray(from_vec, float), np.asarray(to_vec, float), max_angle_rad)
    if found is None:
        return np.eye(3)
    axis, angle = found
    return axis_angle_matrix(np.array(axis), angle)


def next_grip_vector(
    grip_prev: np.ndarray,
    optimised_diff_prev: np.ndarray,
    predicted_diff: np.ndarray,
    max_angle_rad: float = np.pi,
) -> np.ndarray:
    """g_i = T_i g_{i-1}, with T_i the minimal rotation optimised_diff_prev -> predicted_diff
    (Rodrigues' formula applied to the vector: the same rotation, no matrix built)."""
    return np.array(rotated_grip(grip_prev, optimised_diff_prev, predicted_diff, max_angle_rad))


def rotated_grip(
    grip_prev: Sequence[float],
    optimised_diff_prev: Sequence[float],
    predicted_diff: Sequence[float],
    max_angle_rad: float = np.pi,
) -> tuple[float, float, float]:
    """:func:`next_grip_vector` in plain floats, for the grip step's fast path (which runs on
    3-vectors every cycle, where numpy's per-call overhead is most of the cost)."""
    gx, gy, gz = map(float, grip_prev)
    found = _minimal_axis_angle(optimised_diff_prev, predicted_diff, max_angle_rad)
    if found is None:
        return gx, gy, gz
    (kx, ky, kz), angle = found
    cos_a, sin_a = math.cos(angle), math.sin(angle)
    along = (kx * gx + ky * gy + kz * gz) * (1.0 - cos_a)
    return (
        gx * cos_a + (ky * gz - kz * gy) * sin_a + kx * along,
        gy * cos_a + (kz * gx - kx * gz) * sin_a + ky * along,
        gz * cos_a + (kx * gy - ky * gx) * sin_a + kz * along,
    )


def closed_form_hands(
    pred_left: np.ndarray, pred_right: np.ndarray, grip: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Exact minimiser of |x_l - p_l|^2 + |x_r - p_r|^2 s.t. x_l - x_r = g.

    Substituting x_l = m + g/2, x_r = m - g/2 leaves |m - mean(p)|^2 plus a
    constant, so the midpoint shifts to the predicted midpoint and the hands sit
    at +-g/2 around it.
    """
    left, right = closed_form_floats(*(np.asarray(v, float).tolist() for v in (pred_left, pred_right, grip)))
    return np.array(left), np.array(right)


def closed_form_floats(
    pred_left: Sequence[float], pred_right: Sequence[float], grip: Sequence[float]
) -> tuple[list[float], list[float]]:
    """:func:`closed_form_hands` on plain floats (the same operations per coordinate)."""
    (lx, ly, lz), (rx, ry, rz), (gx, gy, gz) = pred_left, pred_right, grip
    mx, my, mz = 0.5 * (lx + rx), 0.5 * (ly + ry), 0.5 * (lz + rz)
    hx, hy, hz = 0.5 * gx, 0.5 * gy, 0.5 * gz
    return [mx + hx, my + hy, mz + hz], [mx - hx, my - hy, mz - hz]
