"""Lengths of small vectors, computed as numpy computes them but without its per-call cost.

The loops that run at the mocap or control rate (planners, the synthetic receiver) take
norms of 3-vectors and of a pair of them many times a step; ``np.linalg.norm``'s argument
handling costs several times its arithmetic there. These give the same numbers, to the bit.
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
