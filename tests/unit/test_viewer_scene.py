"""Pieces of the web viewer that need no browser."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from shared.viewer.scene import quat_z_to


@pytest.mark.parametrize("direction", [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1), (0.3, -0.4, 0.8), (-1, 2, -3)])
def test_quat_turns_z_onto_the_segment_direction(direction) -> None:
    d = np.array(direction, dtype=float)
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, quat_z_to(d))  # MuJoCo's quaternions are w, x, y, z too
    np.testing.assert_allclose(matrix.reshape(3, 3) @ [0, 0, 1], d / np.linalg.norm(d), atol=1e-12)
