"""The simulator step object: commands and receiver hands in, physics, state out.

Pure and bus-free like every core step: the ``sim`` service only adapts messages to
``apply_command`` / ``set_receiver_hands`` / ``step`` / ``state``. Same inputs give the
same trajectory (fresh ``MjData`` on every reset, single-threaded MuJoCo).

Lenient on input because it only executes: a non-finite or malformed command is
ignored and counted, an out-of-range one is clamped and counted; it never raises on a
streamed input. Setup (``reset``) is strict: a q0 that does not hold the object raises.
"""

from __future__ import annotations

import math
from types import MappingProxyType

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from shared.errors import ConfigError
from shared.robot.franka_limits import PANDA
from shared.robot.posture import checked_rest_posture
from shared.sim.config import SimConfig
from shared.sim.drop import DropDetector
from shared.sim.grasp import GraspLogic
from shared.sim.holding import holding_posture
from shared.sim.joint_generator import JointGenerator
from shared.objects import HandoverObject, get_object
from shared.sim.scene import RECEIVER_PARK_M, SIDES, Scene, build_scene
from shared.sim.state import SimState
from shared.vectors import all_finite, any_true, vector_norm

DEFAULT_OBJECT = "dishes"
# How far the TCP distance of a given q0 may differ from the object's grip width.
GRIP_WIDTH_TOLERANCE_M = 0.01


def _finite_vector(value: ArrayLike, size: int) -> np.ndarray | None:
    """``value`` as a float array of shape (size,), or None when malformed or non-finite."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return None
    if array.shape != (size,) or not all_finite(array):
        return None
    return array


def _held_object_quat_wxyz(data: mujoco.MjData, tcp_bodies: np.ndarray) -> np.ndarray:
    """Object orientation as the hands hold it: y along right->left TCP, z along the fingers.

    The finger axis (TCP y) of each hand is taken with its sign turned upward, so a
    pinch's pads lie flat on the object's top and bottom faces.
    """
    left, right = (data.xpos[b] for b in tcp_bodies)
    y_axis = (left - right) / np.linalg.norm(left - right)
    fingers = [data.xmat[b].reshape(3, 3)[:, 1] for b in tcp_bodies]
    z_axis = sum(f if f[2] >= 0 else -f for f in fingers)
    z_axis = z_axis - np.dot(z_axis, y_axis) * y_axis
    z_axis /= np.linalg.norm(z_axis)
    rot = np.column_stack([np.cross(y_axis, z_axis), y_axis, z_axis])
    quat_wxyz = np.empty(4)
    mujoco.mju_mat2Quat(quat_wxyz, rot.flatten())
    return quat_wxyz


class Simulator:
    """Both arms, grippers, one object and the receiver's hands in MuJoCo physics."""

    def __init__(self, config: SimConfig | None = None, *, rest_posture_rad: ArrayLike | None = None) -> None:
        """``rest_posture_rad``: the posture the cell's IK pulls toward
        (``shared.robot.posture.configured_rest_posture``), which the default holding
        posture settles toward; None: the project's rest posture."""
        self.config = config if config is not None else SimConfig()
        self._rest_rad = None if rest_posture_rad is None else checked_rest_posture(
            np.asarray(rest_posture_rad, dtype=float).tolist(), "Simulator's rest_posture_rad")
        self._scenes: dict[str, Scene] = {}
        self._holding_q: dict[str, np.ndarray] = {}
        kp = np.tile(np.array(self.config.arm_kp_nm_per_rad), 2)
        self._kv_over_kp_s = np.tile(np.array(self.config.arm_kv_nms_per_rad), 2) / kp
        self._kp = kp
        self.reset()

    # -- setup -------------------------------------------------------------------------

    def _scene_for(self, obj: HandoverObject) -> Scene:
        """Compiled cell per object, cached: switching objects must not recompile each time."""
        if obj.name not in self._scenes:
            self._scenes[obj.name] = build_scene(self.config, obj)
        return self._scenes[obj.name]

    def _default_q0(self, scene: Scene) -> np.ndarray:
        if scene.obj.name not in self._holding_q:
            self._holding_q[scene.obj.name] = holding_posture(
                scene, grip_width_m=scene.obj.grip_width_m, center_m=np.array(self.config.hold_center_m),
                rest_rad=self._rest_rad,
            )
        return self._holding_q[scene.obj.name].copy()

    def _checked_q0(self, q0: ArrayLike, scene: Scene) -> np.ndarray:
        q = _finite_vector(q0, 14)
        index = scene.index
        if q is None or np.any(q < index.arm_lower_rad) or np.any(q > index.arm_upper_rad):
            raise ConfigError("q0 must be 14 finite joint angles (left j1..7, right j1..7) within the joint limits")
        return q

    def reset(self, object_name: str = DEFAULT_OBJECT, q0: ArrayLike | None = None) -> SimState:
        """Start a handover: arms at ``q0``, the object held between the closed grippers.

        Without ``q0`` a holding posture for the object's grip width at
        ``config.hold_center_m`` is used. The object is placed between the TCPs and both
        robot welds are engaged, so the robot holds it from t = 0.
        """
        scene = self._scene_for(get_object(object_name))
        q = self._default_q0(scene) if q0 is None else self._checked_q0(q0, scene)
        model, index = scene.model, scene.index
        data = mujoco.MjData(model)
        finger_travel_m = 0.5 * scene.obj.closed_opening_m
        data.qpos[index.arm_qpos_adr] = q
        data.qpos[index.finger_qpos_adr] = finger_travel_m
        data.qpos[index.mimic_qpos_adr] = finger_travel_m
        for side, mocap in zip(SIDES, index.receiver_mocap):
            data.mocap_pos[mocap] = RECEIVER_PARK_M[side]
        mujoco.mj_kinematics(model, data)
        grip_width_m = float(np.linalg.norm(data.xpos[index.tcp_bodies[0]] - data.xpos[index.tcp_bodies[1]]))
        if abs(grip_width_m - scene.obj.grip_width_m) > GRIP_WIDTH_TOLERANCE_M:
            raise ConfigError(
                f"q0 puts the TCPs {grip_width_m:.3f} m apart but {scene.obj.name!r} is held at "
                f"{scene.obj.grip_width_m:.3f} m (tolerance {GRIP_WIDTH_TOLERANCE_M} m)"
            )
        left, right = (data.xpos[b] for b in index.tcp_bodies)
        data.qpos[index.object_qpos_adr : index.object_qpos_adr + 3] = 0.5 * (left + right)
        data.qpos[index.object_qpos_adr + 3 : index.object_qpos_adr + 7] = _held_object_quat_wxyz(
            data, index.tcp_bodies
        )
        self._scene, self._data = scene, data
        self._grasps = GraspLogic(scene, self.config)
        self._drops = DropDetector(scene, self.config)
        self._gripper_command_m = np.zeros(2)
        # the modelled arm is example-robot-data's Panda, so Franka's Panda limits apply
        self._generator = JointGenerator(q, limits=PANDA, cycle_s=model.opt.timestep,
                                         command_period_s=self.config.command_period_s)
        self._due_s = 0.0
        self._acceleration, self._inertia_torque = np.zeros(model.nv), np.zeros(model.nv)
        self._receiver_grasping = True
        self._dropped = False
        self._rejected_commands = self._clamped_commands = self._rejected_receiver = 0
        data.ctrl[index.arm_actuators] = q
        data.ctrl[index.gripper_actuators] = 0.0
        mujoco.mj_forward(model, data)
        self._grasps.hold_with_robot(data)
        return self.state()

    # -- inputs ------------------------------------------------------------------------

    def apply_command(self, q: ArrayLike, gripper: ArrayLike) -> bool:
        """A new command: q (14,) rad for the joint generator, gripper openings (2,) m.

        The arms do not jump to ``q``: the joint generator (``shared.sim.joint_generator``)
        takes it as its newest target and the servos follow the generator from the next
        physics step on.

        Returns False (and counts it) when the command is ignored: wrong shape or any
        non-finite value. Out-of-limit values are clamped into range and counted.
        """
        q_cmd, gripper_cmd = _finite_vector(q, 14), _finite_vector(gripper, 2)
        if q_cmd is None or gripper_cmd is None:
            self._rejected_commands += 1
            return False
        index = self._scene.index
        q_clamped = np.clip(q_cmd, index.arm_lower_rad, index.arm_upper_rad)
        gripper_clamped = np.clip(gripper_cmd, 0.0, index.gripper_max_opening_m)
        if not (np.array_equal(q_clamped, q_cmd) and np.array_equal(gripper_clamped, gripper_cmd)):
            self._clamped_commands += 1
        self._generator.command(q_clamped)
        self._data.ctrl[index.gripper_actuators] = 0.5 * gripper_clamped
        self._gripper_command_m = gripper_clamped
        return True

    def set_receiver_hands(self, left: ArrayLike, right: ArrayLike, *, grasping: bool = True) -> bool:
        """Move the receiver's palms to ``left`` / ``right`` (3,) m, world frame.

        ``grasping`` False means the person lets go. Malformed input is ignored and counted.
        """
        left_m, right_m = _finite_vector(left, 3), _finite_vector(right, 3)
        if left_m is None or right_m is None:
            self._rejected_receiver += 1
            return False
        mocap = self._scene.index.receiver_mocap
        self._data.mocap_pos[mocap[0]] = left_m
        self._data.mocap_pos[mocap[1]] = right_m
        self._receiver_grasping = bool(grasping)
        return True

    # -- physics -----------------------------------------------------------------------

    def step(self, duration_s: float) -> SimState:
        """Advance physics by ``duration_s`` in whole physics steps (at least one).

        The steps keep the simulated time on the sum of all requested durations, so a
        120 Hz loop over 1 kHz physics alternates 8 and 9 steps instead of drifting 4 %.
        Each step the arm servos get the joint generator's reference for the step's start,
        shifted by kv/kp x its velocity plus M(q) x its acceleration / kp: a position
        actuator applies kp (ctrl - q) - kv qd, so that is kp (q_ref - q) +
        kv (qd_ref - qd) + M qdd_ref, the feed-forward with which Franka's joint
        controller tracks its stream (without the inertia term an arm accelerating at
        Franka's limits trails by M a / kp, millimetres at the hand, and the two hands of
        a held object drift apart). Then the generator advances one cycle.
        """
        if not (math.isfinite(duration_s) and duration_s > 0):
            raise ConfigError(f"duration_s={duration_s} must be finite and > 0")
        model, data, index = self._scene.model, self._data, self._scene.index
        self._due_s += duration_s
        for _ in range(max(1, round((self._due_s - data.time) / model.opt.timestep))):
            # the reference for the step's start: the actuator force is taken at the start;
            # M(q) from the previous step's mj_step (qM), one millisecond old
            reference = self._generator.sample
            self._acceleration[index.arm_dof_adr] = reference.acceleration_rad_s2
            mujoco.mj_mulM(model, data, self._inertia_torque, self._acceleration)
            data.ctrl[index.arm_actuators] = (reference.position_rad + self._kv_over_kp_s * reference.velocity_rad_s
                                              + self._inertia_torque[index.arm_dof_adr] / self._kp)
            self._generator.update()
            self._grasps.update(data, self._gripper_command_m, self._receiver_grasping)
            mujoco.mj_step(model, data)
        held = any_true(data.eq_active[index.robot_welds]) or any_true(data.eq_active[index.receiver_welds])
        self._dropped = self._dropped or self._drops.dropped(data, held=held)
        return self.state()

    # -- outputs -----------------------------------------------------------------------

    @property
    def scene(self) -> Scene:
        """The compiled cell of the current object and its address index."""
        return self._scene

    @property
    def model(self) -> mujoco.MjModel:
        """The compiled cell of the current object (for rendering and inspection)."""
        return self._scene.model

    @property
    def data(self) -> mujoco.MjData:
        """The live physics state; read it, do not write it."""
        return self._data

    @property
    def obj(self) -> HandoverObject:
        """The object of the current handover."""
        return self._scene.obj

    def state(self) -> SimState:
        """Snapshot of the cell (copies; safe to keep)."""
        data, index = self._data, self._scene.index
        tcp = index.tcp_bodies
        left, right = data.xpos[tcp[0]].copy(), data.xpos[tcp[1]].copy()
        obj_adr = index.object_qpos_adr
        return SimState(
            time_s=float(data.time),
            q=data.qpos[index.arm_qpos_adr].copy(),
            qd=data.qvel[index.arm_dof_adr].copy(),
            hands=MappingProxyType({"left": left, "right": right}),
            hands_quat_wxyz=MappingProxyType({s: data.xquat[b].copy() for s, b in zip(SIDES, tcp)}),
            gripper=data.qpos[index.finger_qpos_adr] + data.qpos[index.mimic_qpos_adr],
            object_pos_m=data.qpos[obj_adr : obj_adr + 3].copy(),
            object_quat_wxyz=data.qpos[obj_adr + 3 : obj_adr + 7].copy(),
            object_held_by_robot=tuple(bool(v) for v in self._grasps.robot_holding(data)),
            object_held_by_receiver=tuple(bool(v) for v in self._grasps.receiver_holding(data)),
            object_dropped=self._dropped,
            grip_width_m=vector_norm(left - right),
            rejected_commands=self._rejected_commands,
            clamped_commands=self._clamped_commands,
            rejected_receiver=self._rejected_receiver,
            receiver_touches=self._grasps.receiver_touching(data),
        )
