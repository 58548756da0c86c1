"""A human-like rest posture for the default mount (hung from a shoulder bar, tilted 0.35 rad).

Found offline by minimising, per arm, TCP error to (0.40, +-0.18, 0.95) m, the
approach (TCP z) axis pointing at the other hand, a low and outward elbow and
distance to joint-range centres, from the old rest posture and 30 random starts
(L-BFGS-B; see docs/robot.md). With the tilt the shoulder sits on the other side of
joint 2's zero (j2 +0.64), clear of the alignment of joints 1 and 3 at j2 = 0.
The right arm is the mirror image: in a Panda mirrored through the xz-plane the odd
joints (1, 3, 5, 7) change sign and the even ones keep it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from shared.errors import ConfigError

REST_LEFT_RAD = (-1.29, 0.643, 1.162, -2.073, 0.991, 1.801, 0.0)
_MIRROR_SIGNS = np.array([-1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def mirror_arm(q_arm_rad: np.ndarray) -> np.ndarray:
    """Joint angles of the mirrored arm that produce the mirror-image pose."""
    return _MIRROR_SIGNS * np.asarray(q_arm_rad, dtype=float)


def rest_posture() -> np.ndarray:
    """q (14,): left j1..7 then right j1..7 of the rest posture (rad)."""
    left = np.array(REST_LEFT_RAD)
    return np.concatenate([left, mirror_arm(left)])


def checked_rest_posture(values: Sequence[float], where: str) -> np.ndarray:
    """``values`` as q (14,), or a ConfigError naming ``where`` if they are not 14 finite angles."""
    if len(values) != 14 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in values):
        raise ConfigError(f"{where} needs 14 finite angles, got {list(values)!r}")
    return np.array(values, dtype=float)


def configured_rest_posture(tree: Mapping[str, Any]) -> np.ndarray:
    """q (14,) that the cell's IK pulls every posture toward: ``ik.rest_posture_rad`` of the
    configuration tree, else :func:`rest_posture`.

    The holding posture a handover starts from settles toward it (``shared.sim.holding``);
    one that settled toward another posture makes the IK swing the elbows there during the
    reach. Read from the tree rather than through ``IkConfig``, so the simulator and the
    arms' driver do not import the IK's solver to learn one posture."""
    values = (tree.get("ik") or {}).get("rest_posture_rad")
    return rest_posture() if values is None else checked_rest_posture(values, "ik.rest_posture_rad")
