"""Grip-width stage: keep the object's width while following the predicted hands."""

from shared.grip.config import GripConfig
from shared.grip.constraints import GripConstraint, MinHeight, StepBound, WorkspaceBox
from shared.grip.grip_vector import closed_form_hands, minimal_rotation, next_grip_vector
from shared.grip.qp import GripQp, QpSolution
from shared.grip.step import GripResult, GripStatus, GripStep

__all__ = [
    "GripConfig",
    "GripConstraint",
    "GripQp",
    "GripResult",
    "GripStatus",
    "GripStep",
    "MinHeight",
    "QpSolution",
    "StepBound",
    "WorkspaceBox",
    "closed_form_hands",
    "minimal_rotation",
    "next_grip_vector",
]
