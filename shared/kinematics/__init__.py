"""Bimanual inverse kinematics (PlaCo) with exact final safety guarantees."""

from shared.kinematics.config import IkConfig
from shared.kinematics.ik import BimanualIK, IkResult
from shared.kinematics.placo_model import PlacoBimanual
from shared.kinematics.safety import back_off_to_clearance, command_bounds, intersect_bounds

__all__ = ["BimanualIK", "IkConfig", "IkResult", "PlacoBimanual", "back_off_to_clearance", "command_bounds",
           "intersect_bounds"]
