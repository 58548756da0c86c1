"""Trajectory metrics comparing a controller's hands with the human giver's."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def rmse_m(pred: NDArray[np.float64], ref: NDArray[np.float64]) -> float:
    """Root mean squared hand position error over time and hands; (T, 3k) inputs."""
    err = (pred - ref).reshape(len(pred), -1, 3)
    return float(np.sqrt(np.mean(np.sum(err**2, axis=-1))))


def dtw_m(pred: NDArray[np.float64], ref: NDArray[np.float64]) -> float:
    """Dynamic time warping distance, mean per aligned step, of (T, 3k) trajectories;
    the per-step cost is the mean hand distance (metres)."""
    n, m = len(pred), len(ref)
    cost = np.linalg.norm((pred[:, None, :] - ref[None, :, :]).reshape(n, m, -1, 3), axis=-1).mean(axis=-1)
    acc = np.full((n + 1, m + 1), np.inf)
    steps = np.zeros((n + 1, m + 1))
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            choices = ((acc[i - 1, j - 1], steps[i - 1, j - 1]), (acc[i - 1, j], steps[i - 1, j]), (acc[i, j - 1], steps[i, j - 1]))
            best, length = min(choices)
            acc[i, j] = cost[i - 1, j - 1] + best
            steps[i, j] = length + 1
    return float(acc[n, m] / steps[n, m])


def mean_squared_jerk(pos: NDArray[np.float64], rate_hz: float) -> float:
    """Mean squared jerk (m^2/s^6) of (T, 3k) positions by third differences."""
    if len(pos) < 4:
        return float("nan")
    jerk = np.diff(pos, n=3, axis=0) * rate_hz**3
    return float(np.mean(np.sum(jerk.reshape(len(jerk), -1, 3) ** 2, axis=-1)))


def arrival_time_s(centre: NDArray[np.float64], point: NDArray[np.float64], rate_hz: float, tol_m: float) -> float:
    """First time (s) the (T, 3) hand centre comes within ``tol_m`` of ``point``; NaN if never."""
    inside = np.flatnonzero(np.linalg.norm(centre - point, axis=1) <= tol_m)
    return float(inside[0] / rate_hz) if inside.size else float("nan")
