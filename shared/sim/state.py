"""What the simulator reports after every step (mirrors the ``robot/state`` message)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from shared.errors import ContractError

_SHAPES = {"q": (14,), "qd": (14,), "gripper": (2,), "object_pos_m": (3,), "object_quat_wxyz": (4,)}


@dataclass(frozen=True)
class SimState:
    """One snapshot of the cell in the robot world frame (z up, x toward the receiver).

    q (14,) rad and qd (14,) rad/s: left j1..7 then right j1..7.
    hands / hands_quat_wxyz: TCP position (3,) m and orientation (4,) per side, keys
        "left" and "right".
    gripper (2,): measured opening (left, right) in metres.
    object_held_by_robot / object_held_by_receiver: (left, right) weld active.
    object_dropped: latched since the last reset (see ``shared.sim.drop``).
    grip_width_m: current distance between the two robot TCPs.
    rejected_commands / clamped_commands / rejected_receiver: input counters since reset.
    """

    time_s: float
    q: np.ndarray
    qd: np.ndarray
    hands: Mapping[str, np.ndarray]
    hands_quat_wxyz: Mapping[str, np.ndarray]
    gripper: np.ndarray
    object_pos_m: np.ndarray
    object_quat_wxyz: np.ndarray
    object_held_by_robot: tuple[bool, bool]
    object_held_by_receiver: tuple[bool, bool]
    object_dropped: bool
    grip_width_m: float
    rejected_commands: int
    clamped_commands: int
    rejected_receiver: int
    receiver_touches: bool = False
    """A receiver palm touches the object (within the grasp logic's attach distance),
    holding it or not: from then on the object's width is no longer the robot's alone."""

    def __post_init__(self) -> None:
        for name, shape in _SHAPES.items():
            value = getattr(self, name)
            if value.shape != shape:
                raise ContractError(f"SimState.{name} has shape {value.shape}, expected {shape}")
            value.setflags(write=False)
        for name, size in (("hands", 3), ("hands_quat_wxyz", 4)):
            mapping = getattr(self, name)
            if set(mapping) != {"left", "right"} or any(v.shape != (size,) for v in mapping.values()):
                raise ContractError(f"SimState.{name} needs keys left/right with ({size},) arrays")
            for value in mapping.values():
                value.setflags(write=False)

    @property
    def receiver_holds(self) -> bool:
        """Both receiver hands hold the object: what the pipeline waits for to release."""
        return all(self.object_held_by_receiver)

    @property
    def robot_holds(self) -> bool:
        """At least one robot hand still holds the object."""
        return any(self.object_held_by_robot)
