"""The real cell's state as the pipeline needs it: measured arms, estimated object and holds.

With real arms there is no physics engine to say who holds the object. The robot's
holds come from the grippers (a Franka Hand reports whether its last grasp holds
something); the receiver's from the mocap: a tracked hand within ``touch_m`` of the
object's box holds it. The object is where mocap tracks it when it is tracked, else
held rigidly by the gripping hands while the robot holds it (between both; when one hand
lets go first, the two hands' reports arrive apart, it keeps its place on the other one
rather than jumping to that hand's TCP), else, once the receiver held it
with both hands when the robot let go, carried by the receiver's hands (a person who
has taken the object keeps it, as in the simulated cell), else where it was last seen.
It is never reported dropped (nothing here can tell). The snapshot has the simulator's shape (``SimState``), so the
handover is judged by the same rule (``EpisodeMonitor``) and published by the same
adapter as in the simulated cell.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from scipy.spatial.transform import Rotation

from shared.objects import HandoverObject
from shared.sim.state import SimState

_IDENTITY_WXYZ = np.array([1.0, 0.0, 0.0, 0.0])


@dataclass(frozen=True)
class Measured:
    """One read of both arms: q, dq (14,), TCP poses 4x4 (left, right), gripper widths
    [m] and whether each hand holds something."""

    time_s: float
    q: np.ndarray
    dq: np.ndarray
    T_world_tcp: tuple[np.ndarray, np.ndarray]
    gripper_m: np.ndarray
    grasped: tuple[bool, bool]


def point_box_distance_m(point: np.ndarray, center: np.ndarray, half_extents: np.ndarray) -> float:
    """Distance from ``point`` to an axis-aligned box (0 inside)."""
    outside = np.maximum(np.abs(np.asarray(point) - center) - half_extents, 0.0)
    return float(np.linalg.norm(outside))


class CellObserver:
    """Keeps the object estimate between reads; one per handover (``reset``)."""

    def __init__(self, obj: HandoverObject, *, touch_m: float) -> None:
        self.touch_m = touch_m
        self.reset(obj)

    def reset(self, obj: HandoverObject) -> None:
        """A new handover of ``obj``: its position is unknown until the hands hold it."""
        self.obj = obj
        self._half = np.array(obj.half_extents_m)
        self._object_m: np.ndarray | None = None
        self._gripped_by: tuple[bool, bool] = (False, False)  # the hands the grip offset is measured from
        self._grip_offset_m = np.zeros(3)  # object - gripping TCPs' midpoint
        self._carried_offset_m: np.ndarray | None = None  # object - receiver hands' midpoint
        self._receiver_held = False

    def observe(self, measured: Measured, receiver: tuple[np.ndarray, np.ndarray] | None,
                tracked_object_m: np.ndarray | None = None) -> SimState:
        """The snapshot for this read; ``receiver`` is the newest mocap (left, right) hands."""
        tcp = [T[:3, 3].copy() for T in measured.T_world_tcp]
        grasped = (bool(measured.grasped[0]), bool(measured.grasped[1]))
        robot_holds = any(grasped)
        middle = None if receiver is None else 0.5 * (np.asarray(receiver[0]) + np.asarray(receiver[1]))
        if robot_holds:
            self._carried_offset_m = None
        if tracked_object_m is not None:
            self._object_m = np.asarray(tracked_object_m, dtype=float)
        elif robot_holds:
            gripping = np.mean([p for p, held in zip(tcp, grasped) if held], axis=0)
            if grasped != self._gripped_by:  # a hand took hold or let go: the object stays put
                self._grip_offset_m = np.zeros(3) if self._object_m is None else self._object_m - gripping
            self._object_m = gripping + self._grip_offset_m
        elif self._carried_offset_m is not None and middle is not None:
            self._object_m = middle + self._carried_offset_m
        elif self._object_m is None:
            self._object_m = 0.5 * (tcp[0] + tcp[1])
        self._gripped_by = grasped
        receiver_holds = (False, False)
        if receiver is not None:
            receiver_holds = tuple(
                point_box_distance_m(hand, self._object_m, self._half) <= self.touch_m for hand in receiver)
            if not robot_holds and self._carried_offset_m is None and (all(receiver_holds) or self._receiver_held):
                self._carried_offset_m = self._object_m - middle  # taken over: it goes with the hands
            if self._carried_offset_m is not None:
                receiver_holds = (True, True)
        self._receiver_held = all(receiver_holds)
        quats = {side: Rotation.from_matrix(T[:3, :3]).as_quat(scalar_first=True)
                 for side, T in zip(("left", "right"), measured.T_world_tcp)}
        return SimState(
            time_s=measured.time_s,
            q=np.asarray(measured.q, dtype=float).copy(),
            qd=np.asarray(measured.dq, dtype=float).copy(),
            hands=MappingProxyType({"left": tcp[0], "right": tcp[1]}),
            hands_quat_wxyz=MappingProxyType(quats),
            gripper=np.asarray(measured.gripper_m, dtype=float).copy(),
            object_pos_m=self._object_m.copy(),
            object_quat_wxyz=_IDENTITY_WXYZ.copy(),
            object_held_by_robot=grasped,
            object_held_by_receiver=(bool(receiver_holds[0]), bool(receiver_holds[1])),
            object_dropped=False,
            grip_width_m=float(np.linalg.norm(tcp[0] - tcp[1])),
            rejected_commands=0,
            clamped_commands=0,
            rejected_receiver=0,
        )
