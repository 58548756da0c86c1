"""Grip-width stage: keep the object's width while following the predicted hands.

Only the light parts are re-exported here (configuration, the grip-vector
geometry), so reading ``grip.*`` (the planners read its workspace boxes) does not
load CVXPY. The solver side is imported from its modules: ``shared.grip.step``
(``GripStep``, ``GripResult``, ``GripStatus``), ``shared.grip.qp`` and
``shared.grip.constraints``.
"""

from shared.grip.config import GripConfig
from shared.grip.grip_vector import closed_form_hands, minimal_rotation, next_grip_vector

__all__ = [
    "GripConfig",
    "closed_form_hands",
    "minimal_rotation",
    "next_grip_vector",
]
