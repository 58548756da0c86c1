"""IK weights, margins and limits (the lead mirrors these in config/handover.yaml)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from shared.errors import ConfigError
from shared.robot import MountConfig, rest_posture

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
    velocity_scale: fraction of the URDF joint velocity limits the IK may use.
    reach_tol_m: a hand counts as ``reached`` within this distance of its target.
    max_target_distance_m: targets farther than this from the arm base are pulled
        in along the same direction (keeps tasks well conditioned; Panda reach 0.855 m).
    """

    mount: MountConfig = field(default_factory=MountConfig)
    position_weight: float = 100.0
    orientation_weight: float = 0.1
    posture_weight: float = 1e-3
    regularization_weight: float = 1e-5
    self_collisions: bool = True
    self_collision_margin_m: float = 0.02
    self_collision_trigger_m: float = 0.08
    velocity_scale: float = 1.0
    reach_tol_m: float = 1e-3
    max_target_distance_m: float = 1.2
    rest_posture_rad: tuple[float, ...] = _DEFAULT_REST

    def __post_init__(self) -> None:
        positive = ("position_weight", "velocity_scale", "reach_tol_m", "max_target_distance_m",
                    "self_collision_trigger_m")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"IkConfig.{name}={value} must be finite and > 0")
        for name in ("orientation_weight", "posture_weight", "regularization_weight", "self_collision_margin_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ConfigError(f"IkConfig.{name}={value} must be finite and >= 0")
        if self.velocity_scale > 1.0:
            raise ConfigError(f"IkConfig.velocity_scale={self.velocity_scale} must be <= 1 (URDF limits)")
        if self.self_collision_trigger_m <= self.self_collision_margin_m:
            raise ConfigError("IkConfig.self_collision_trigger_m must exceed self_collision_margin_m")
        if len(self.rest_posture_rad) != 14 or not all(math.isfinite(v) for v in self.rest_posture_rad):
            raise ConfigError(f"IkConfig.rest_posture_rad needs 14 finite angles, got {len(self.rest_posture_rad)}")
