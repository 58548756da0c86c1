"""Configuration of the simulated cell: physics rate, drives, grasp and drop rules.

Defaults follow the real hardware where it is documented: Franka's joint torque
limits (87 Nm for joints 1-4, 12 Nm for 5-7) come from the URDF, the physics steps at
Franka's 1 kHz control rate with a jerk-limited joint generator at Franka's joint limits
(``shared.robot.franka_limits``), the gains are those that make a torque-limited
position servo track within milliradians, and the gripper squeezes with the Panda hand's
70 N continuous force.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from shared.errors import ConfigError
from shared.robot import ARM_DOF, MountConfig

Vec3 = tuple[float, float, float]
Gains7 = tuple[float, float, float, float, float, float, float]

MAX_TIMESTEP_S = 0.001  # physics >= 1 kHz: the joint generator steps with it, at Franka's control rate


def _positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(f"{name}={value} must be finite and > 0")


@dataclass(frozen=True)
class SimConfig:
    """Everything that shapes the simulated cell.

    mount: the bimanual model; the simulator loads the very URDF the IK uses for the
        same mount. Collision flavour "mesh" (default here) gives the fingers their box
        pads, which is what touches the object; kinematics do not depend on it.
    arm_kp_nm_per_rad / arm_kv_nms_per_rad: per-joint position-servo gains j1..j7.
    timestep_s: the physics step, which is also the joint generator's cycle (arm commands
        go through ``shared.sim.joint_generator`` to the servos, as on a Franka).
    command_period_s: the nominal interval between joint commands (the sim service
        sets it from control.rate_hz): the generator gives each command a slot of this
        length in the stream and extrapolates the newest for 2.5 of them.
    arm_armature_kgm2: reflected rotor inertia; also keeps stiff servos stable.
    gripper_*: servo on each hand's finger joint; the opening is twice the joint travel.
    weld_timeconst_s: stiffness of every grasp weld (MuJoCo solref time constant): five
        physics steps, as 10 ms was at 500 Hz; at the arms' new pace a 10 ms weld let a held
        book lag into the fingers and strain the grip 1.5 mm, 5 ms keeps it at 0.5 mm.
    attach_distance_m: a closed hand (or a receiver hand) takes hold of the object when
        its geometry is within this distance of the object's surface.
    grip_tolerance_m: a gripper grips while its commanded opening is at most the
        object's closed opening plus this (fingers commanded onto or into the object).
    drop_height_m / drop_speed_mps: the object counts as dropped when its centre goes
        below drop_height_m, it touches the floor, or nobody holds it and it falls
        faster than drop_speed_mps.
    hold_center_m: where the default holding posture (no q0 given) puts the object: where
        the human givers of the demonstrations hold it before reaching (~0.29 m in front,
        ~1.0 m high), so the learnt reach starts from the pose it was learnt from.
    """

    timestep_s: float = MAX_TIMESTEP_S
    mount: MountConfig = field(default_factory=lambda: MountConfig(collision="mesh"))
    urdf_dir: Path | None = None
    arm_kp_nm_per_rad: Gains7 = (4500.0, 4500.0, 3500.0, 3500.0, 2000.0, 2000.0, 2000.0)
    arm_kv_nms_per_rad: Gains7 = (450.0, 450.0, 350.0, 350.0, 200.0, 200.0, 200.0)
    command_period_s: float = 0.02
    arm_armature_kgm2: float = 0.1
    gripper_kp_n_per_m: float = 2000.0
    gripper_kv_ns_per_m: float = 100.0
    gripper_force_n: float = 70.0
    gripper_armature_kg: float = 0.05
    weld_timeconst_s: float = 0.005
    attach_distance_m: float = 0.01
    grip_tolerance_m: float = 0.005
    drop_height_m: float = 0.2
    drop_speed_mps: float = 0.5
    hold_center_m: Vec3 = (0.29, 0.0, 1.0)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.timestep_s) and 0 < self.timestep_s <= MAX_TIMESTEP_S):
            raise ConfigError(f"timestep_s={self.timestep_s} must be in (0, {MAX_TIMESTEP_S}] s (>= 1 kHz)")
        for name in ("arm_kp_nm_per_rad", "arm_kv_nms_per_rad"):
            gains = getattr(self, name)
            if len(gains) != ARM_DOF:
                raise ConfigError(f"{name} needs {ARM_DOF} gains (j1..j7), got {len(gains)}")
            for i, gain in enumerate(gains):
                _positive(f"{name}[{i}]", gain)
        for name in (
            "arm_armature_kgm2",
            "command_period_s",
            "gripper_kp_n_per_m",
            "gripper_kv_ns_per_m",
            "gripper_force_n",
            "gripper_armature_kg",
            "attach_distance_m",
            "grip_tolerance_m",
            "drop_height_m",
            "drop_speed_mps",
        ):
            _positive(name, getattr(self, name))
        if not (math.isfinite(self.weld_timeconst_s) and self.weld_timeconst_s >= 2 * self.timestep_s):
            raise ConfigError(
                f"weld_timeconst_s={self.weld_timeconst_s} must be >= 2 * timestep_s "
                f"({2 * self.timestep_s}) for a stable constraint"
            )
        if len(self.hold_center_m) != 3 or not all(math.isfinite(v) for v in self.hold_center_m):
            raise ConfigError(f"hold_center_m={self.hold_center_m} must be 3 finite metres")
