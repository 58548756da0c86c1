"""Grasp, hold and release of the object through run-time weld constraints.

Why welds instead of friction: a frictional squeeze of a 1.6 kg object between two
position-controlled arms is fragile in simulation (a few mm of IK error turns into
large internal forces or slip). So *detection* is physical - a hand must touch the
object (within ``attach_distance_m``) - and the *hold* is a MuJoCo weld frozen at the
relative pose found at that moment. Gravity always acts on the object: with no active
weld it falls.

Rules, evaluated every physics step:
- robot hand: holds while its gripper grips (commanded opening at most the object's
  closed opening + ``grip_tolerance_m``) and, to start holding, touches the object;
  lets go as soon as the gripper is commanded open.
- receiver: takes the object once *both* palms touch it while grasping, as a person
  takes a bimanual object with both hands; lets go when it stops grasping.
"""

from __future__ import annotations

import mujoco
import numpy as np

from shared.sim.config import SimConfig
from shared.sim.contacts import GeomGroups
from shared.sim.scene import Scene

# eq_data layout of a weld: anchor (3), relpose position (3), relpose quat wxyz (4), torquescale (1)
_RELPOS = slice(3, 6)
_RELQUAT_WXYZ = slice(6, 10)


def relative_pose(data: mujoco.MjData, body1: int, body2: int) -> tuple[np.ndarray, np.ndarray]:
    """Pose of ``body2`` in the frame of ``body1``: position (3,) and quaternion wxyz (4,)."""
    quat1_inv_wxyz = np.empty(4)
    mujoco.mju_negQuat(quat1_inv_wxyz, data.xquat[body1])
    pos = np.empty(3)
    mujoco.mju_rotVecQuat(pos, data.xpos[body2] - data.xpos[body1], quat1_inv_wxyz)
    quat_wxyz = np.empty(4)
    mujoco.mju_mulQuat(quat_wxyz, quat1_inv_wxyz, data.xquat[body2])
    return pos, quat_wxyz


class GraspLogic:
    """The four welds of one scene and the rules that switch them."""

    def __init__(self, scene: Scene, config: SimConfig) -> None:
        self._model = scene.model
        self._index = scene.index
        self._attach_distance_m = config.attach_distance_m
        self._grip_below_m = scene.obj.closed_opening_m + config.grip_tolerance_m
        self._robot_holders: list[int] = scene.index.tcp_bodies.tolist()
        self._receiver_holders: list[int] = scene.index.receiver_bodies.tolist()
        self._robot_welds: list[int] = scene.index.robot_welds.tolist()
        self._receiver_welds: list[int] = scene.index.receiver_welds.tolist()
        # groups 0, 1: robot left/right hand; 2, 3: receiver left/right palm
        self._near = GeomGroups(
            self._model.ngeom,
            [*scene.index.hand_geoms, *(np.array([g]) for g in scene.index.receiver_geoms)],
            scene.index.object_geom,
        )

    def _attach(self, data: mujoco.MjData, eq_id: int, holder_body: int) -> None:
        """Freeze the current holder->object pose into the weld and switch it on."""
        pos, quat_wxyz = relative_pose(data, holder_body, self._index.object_body)
        self._model.eq_data[eq_id, 0:3] = 0.0
        self._model.eq_data[eq_id, _RELPOS] = pos
        self._model.eq_data[eq_id, _RELQUAT_WXYZ] = quat_wxyz
        data.eq_active[eq_id] = 1

    def robot_holding(self, data: mujoco.MjData) -> np.ndarray:
        """bool (2,): left, right robot hand welded to the object."""
        return data.eq_active[self._index.robot_welds].astype(bool)

    def receiver_holding(self, data: mujoco.MjData) -> np.ndarray:
        """bool (2,): receiver's left, right hand welded to the object."""
        return data.eq_active[self._index.receiver_welds].astype(bool)

    def receiver_touching(self, data: mujoco.MjData) -> bool:
        """Either receiver palm within ``attach_distance_m`` of the object."""
        return bool(self._near.near(data, self._attach_distance_m)[2:].any())

    def hold_with_robot(self, data: mujoco.MjData) -> None:
        """Start with the object in both robot hands (after the caller placed it there)."""
        for eq_id, body in zip(self._index.robot_welds, self._robot_holders):
            self._attach(data, int(eq_id), int(body))

    def update(self, data: mujoco.MjData, gripper_command_m: np.ndarray, receiver_grasping: bool) -> None:
        """Apply the grasp rules once (call before every physics step).

        On plain Python values: it runs at the physics rate on a handful of flags, where each
        numpy call would cost more than the rule it evaluates (120 -> 40 us per step here)."""
        active = data.eq_active
        flags = active.tolist()
        robot_welds, receiver_welds = self._robot_welds, self._receiver_welds
        grips = [opening <= self._grip_below_m for opening in gripper_command_m.tolist()]
        for grip, weld in zip(grips, robot_welds):
            if not grip:
                active[weld] = flags[weld] = 0
        if not receiver_grasping:
            for weld in receiver_welds:
                active[weld] = flags[weld] = 0
        robot_may_attach = [grip and not flags[weld] for grip, weld in zip(grips, robot_welds)]
        receiver_may_attach = receiver_grasping and not all(flags[weld] for weld in receiver_welds)
        if not (any(robot_may_attach) or receiver_may_attach):
            return  # nothing can change: skip the contact scan
        near = self._near.near(data, self._attach_distance_m).tolist()
        for side, weld in enumerate(robot_welds):
            if robot_may_attach[side] and near[side]:
                self._attach(data, weld, self._robot_holders[side])
        if receiver_may_attach and near[2] and near[3]:
            for weld, body in zip(receiver_welds, self._receiver_holders):
                self._attach(data, weld, body)
