"""Lengths and checks of small vectors, computed as numpy computes them but without its
per-call cost.

The loops that run at the mocap or control rate (planners, the synthetic receiver, the
simulator, the IK) take norms of 3-vectors and check 14-vectors many times a step;
``np.linalg.norm``'s argument handling, and the Python-level dispatch of ``np.all`` and
``np.any``, cost several times their arithmetic there. These give the same answers, to the bit.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray


def vector_norm(v: NDArray[np.float64]) -> float:
    """Euclidean norm of a vector, exactly as ``np.linalg.norm`` computes it (the square root
    of ``v.dot(v)``)."""
    return math.sqrt(v.dot(v))


def row_lengths(rows: NDArray[np.float64]) -> NDArray[np.float64]:
    """Euclidean length of each vector along the last axis, exactly as
    ``np.linalg.norm(rows, axis=-1)`` computes it (the square root of the summed squares)."""
    return np.sqrt(np.add.reduce(rows * rows, axis=-1))


def all_finite(array: NDArray[np.float64]) -> bool:
    """Every entry finite, as ``np.all(np.isfinite(array))`` says, at a third of its cost."""
    return bool(np.count_nonzero(np.isfinite(array)) == array.size)


def all_true(mask: NDArray[np.bool_]) -> bool:
    """``np.all(mask)`` at a third of its cost."""
    return bool(np.count_nonzero(mask) == mask.size)


def any_true(mask: NDArray[np.bool_]) -> bool:
    """``np.any(mask)`` at a third of its cost."""
    return bool(np.count_nonzero(mask))
