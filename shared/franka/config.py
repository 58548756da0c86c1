"""The ``franka.*`` configuration: where the arms are, how they are driven, how the cell runs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shared.errors import ConfigError
from shared.franka.limiter import LimiterConfig

REALTIME = ("ignore", "enforce")


@dataclass(frozen=True)
class GripperDriveConfig:
    """How the Franka Hand is moved on a ``robot/command`` opening.

    speed_mps: finger speed of every move and grasp (the hand's limit is 0.1 m/s).
    force_n: grasping force (the hand holds up to 70 N continuous).
    tolerance_m: openings closer than this to the last one sent are not re-sent.
    grasp_epsilon_m: a grasp counts as holding when the fingers stop anywhere between the
        commanded opening and this much wider (the object's thickness is unknown here).
    """

    speed_mps: float = 0.05
    force_n: float = 40.0
    tolerance_m: float = 0.004
    grasp_epsilon_m: float = 0.08

    def __post_init__(self) -> None:
        if not 0.0 < self.speed_mps <= 0.1:
            raise ConfigError(f"franka.gripper.speed_mps={self.speed_mps} must be in (0, 0.1]")
        if not 0.0 < self.force_n <= 70.0:
            raise ConfigError(f"franka.gripper.force_n={self.force_n} must be in (0, 70] N")
        for name in ("tolerance_m", "grasp_epsilon_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 < value <= 0.08):
                raise ConfigError(f"franka.gripper.{name}={value} must be in (0, 0.08] m")


@dataclass(frozen=True)
class FrankaConfig:
    """The franka driver (``handover run franka``); see docs/robot.md.

    left_host / right_host: each arm's FCI address (the robot's control-box IP); the
        flags ``--left`` / ``--right`` override them.
    realtime: ``enforce`` on a PREEMPT_RT kernel (libfranka refuses to run without
        one), ``ignore`` elsewhere (franky-sim, a development machine).
    rate_hz: joint velocity stream per arm per second (independent of control.rate_hz,
        at which ``robot/state`` is published).
    motion_duration_s: how long each streamed velocity holds if no next one comes: the
        robot's own dead-man switch below the driver's watchdog.
    limiter: the safety bounds of the stream (``shared.franka.limiter``).
    reconnect_min_s / reconnect_max_s: a lost arm is retried after the min, doubling
        up to the max.
    arm_tolerance_rad: the arms count as at that posture within this of it (per joint).
    receiver_touch_m: a receiver hand within this of the object's box holds it (no
        physics here: proximity from mocap stands in for contact).
    episode_timeout_s / clear_distance_m: as ``episode.*`` of the simulated cell.
    """

    left_host: str = "127.0.0.2"
    right_host: str = "127.0.0.3"
    realtime: str = "ignore"
    rate_hz: float = 120.0
    motion_duration_s: float = 0.05
    limiter: LimiterConfig = field(default_factory=LimiterConfig)
    gripper: GripperDriveConfig = field(default_factory=GripperDriveConfig)
    reconnect_min_s: float = 0.2
    reconnect_max_s: float = 5.0
    arm_tolerance_rad: float = 0.01
    receiver_touch_m: float = 0.06

    def __post_init__(self) -> None:
        if self.realtime not in REALTIME:
            raise ConfigError(f"franka.realtime={self.realtime!r}; valid: {', '.join(REALTIME)}")
        if not (math.isfinite(self.rate_hz) and 10.0 <= self.rate_hz <= 1000.0):
            raise ConfigError(f"franka.rate_hz={self.rate_hz} must be within [10, 1000]")
        if not 0.002 <= self.motion_duration_s <= 1.0:
            raise ConfigError(f"franka.motion_duration_s={self.motion_duration_s} must be within [0.002, 1] s")
        if not 0.0 < self.reconnect_min_s <= self.reconnect_max_s:
            raise ConfigError("franka: need 0 < reconnect_min_s <= reconnect_max_s")
        for name in ("arm_tolerance_rad", "receiver_touch_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"franka.{name}={value} must be finite and > 0")
        if not self.left_host or not self.right_host or self.left_host == self.right_host:
            raise ConfigError(f"franka: left_host and right_host must be two addresses, got "
                              f"{self.left_host!r}, {self.right_host!r}")

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz
