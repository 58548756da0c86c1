"""IK weights, margins and limits (the lead mirrors these in config/handover.yaml)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shared.errors import ConfigError
from shared.robot import MountConfig, rest_posture
from shared.robot.posture import checked_rest_posture

_DEFAULT_REST = tuple(float(v) for v in rest_posture())


@dataclass(frozen=True)
class IkConfig:
    """Bimanual IK settings.

    position_weight / orientation_weight / posture_weight / regularization_weight:
        soft task weights (placo). Orientation keeps each gripper's approach (TCP z)
        axis along the grip vector toward the other hand; posture pulls toward the
        human-like rest posture in the null space of the hand tasks.
    self_collision_margin_m: minimum left-vs-right geometry distance; the trigger
        is the distance below which a pair becomes an active constraint.
    hold_orientation_weight / hold_position_weight: while the robot holds an object
        with both hands (``BimanualIK.hold``), soft tasks keep the right TCP's
        orientation and position in the left TCP frame at what they were when the
        hold began. Both hands are clamped to one rigid object, so any change of
        their relative pose strains the grip; the approach-axis task alone leaves
        each hand's roll free. 0 disables the task.
    hold_level_weight: while holding, each TCP's finger axis keeps the world
        direction it had when the hold began (vertical in the holding posture), so
        the pair cannot roll together about the grip axis and tip the object: a
        person hands over a tray level. 0 disables the task.
    velocity_scale: fraction of the URDF joint velocity limits the IK may use; the
        bound applies to consecutive commands, since the servos lag their command
        and a bound from the measured q would cap the arm far below its speed.
    max_tracking_error_rad: the command stays within this of the measured q (per
        joint), so a blocked or moved arm cannot accumulate a runaway command; the
        solver starts from the previous command only while it is this close. It is the
        lowest-priority bound: joint limits, the step bound and clearance come first.
    reach_tol_m: a hand counts as ``reached`` within this distance of its target.
    max_target_distance_m: targets farther than this from the arm base are pulled
        in along the same direction (keeps tasks well conditioned; Panda reach 0.855 m).
    """

    mount: MountConfig = field(default_factory=MountConfig)
    position_weight: float = 100.0
    orientation_weight: float = 0.1
    posture_weight: float = 1e-4
    regularization_weight: float = 1e-3
    self_collisions: bool = True
    self_collision_margin_m: float = 0.02
    self_collision_trigger_m: float = 0.08
    hold_orientation_weight: float = 30.0
    hold_position_weight: float = 1000.0
    hold_level_weight: float = 10.0
    velocity_scale: float = 1.0
    max_tracking_error_rad: float = 0.15
    reach_tol_m: float = 1e-3
    max_target_distance_m: float = 1.2
    rest_posture_rad: tuple[float, ...] = _DEFAULT_REST

    def __post_init__(self) -> None:
        positive = ("position_weight", "velocity_scale", "reach_tol_m", "max_target_distance_m",
                    "self_collision_trigger_m", "max_tracking_error_rad")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"IkConfig.{name}={value} must be finite and > 0")
        non_negative = ("orientation_weight", "posture_weight", "regularization_weight", "self_collision_margin_m",
                        "hold_orientation_weight", "hold_position_weight", "hold_level_weight")
        for name in non_negative:
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"IkConfig.{name}={value} must be finite and >= 0")
        if self.velocity_scale > 1.0:
            raise ConfigError(f"IkConfig.velocity_scale={self.velocity_scale} must be <= 1 (URDF limits)")
        if self.self_collision_trigger_m <= self.self_collision_margin_m:
            raise ConfigError("IkConfig.self_collision_trigger_m must exceed self_collision_margin_m")
        checked_rest_posture(self.rest_posture_rad, "IkConfig.rest_posture_rad")
