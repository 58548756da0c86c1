"""The Franka driver's bus-free core: the safe joint stream, the hands, the real cell's state.

The franky I/O lives in ``services/franka``; everything here runs without a robot
(unit tests drive it with made-up times and measurements).
"""

from shared.franka.config import FrankaConfig, GripperDriveConfig
from shared.franka.episode import CellEpisodes, CellPhase, Started
from shared.franka.gripper import GripAction, GripperCommander, GripperOrder
from shared.franka.limiter import ArmLimiter, LimiterConfig, LimiterCounts, Setpoint
from shared.franka.observed import CellObserver, Measured, point_box_distance_m

__all__ = [
    "ArmLimiter",
    "CellEpisodes",
    "CellObserver",
    "CellPhase",
    "FrankaConfig",
    "GripAction",
    "GripperCommander",
    "GripperDriveConfig",
    "GripperOrder",
    "LimiterConfig",
    "LimiterCounts",
    "Measured",
    "Setpoint",
    "Started",
    "point_box_distance_m",
]
