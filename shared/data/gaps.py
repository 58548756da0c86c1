"""Filling occlusion gaps in numeric columns and blank stretches in phase labels."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def nan_runs(missing: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Half-open [start, stop) runs where ``missing`` is True."""
    padded = np.concatenate([[False], missing, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return list(zip(edges[::2].tolist(), edges[1::2].tolist()))


def fill_gaps(values: NDArray[np.float64], max_gap: int) -> tuple[NDArray[np.float64], list[int]]:
    """Linearly interpolate NaN runs of each column (edges hold the nearest value).

    Returns the filled copy and the lengths of runs longer than ``max_gap`` frames,
    which are filled too so the caller decides (report or skip). A column with no
    finite value at all raises ValueError.
    """
    out = np.array(values, dtype=float, copy=True)
    long_runs: list[int] = []
    idx = np.arange(out.shape[0])
    for c in range(out.shape[1]):
        missing = np.isnan(out[:, c])
        if not missing.any():
            continue
        if missing.all():
            raise ValueError(f"column {c} has no value")
        long_runs += [stop - start for start, stop in nan_runs(missing) if stop - start > max_gap]
        out[missing, c] = np.interp(idx[missing], idx[~missing], out[~missing, c])
    return out, long_runs


def fill_labels(labels: NDArray[np.int64], max_gap: int) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Fill blank labels (-1) with the nearest labelled frame when the blank run is at
    most ``max_gap`` frames; longer runs stay -1 and are returned as a mask to cut."""
    out = labels.copy()
    for start, stop in nan_runs(labels < 0):
        if stop - start > max_gap:
            continue
        for i in range(start, stop):
            before = out[start - 1] if start > 0 else -1
            after = labels[stop] if stop < len(labels) else -1
            near_before = (i - start) < (stop - i)
            out[i] = before if (near_before and before >= 0) or after < 0 else after
    return out, out < 0
