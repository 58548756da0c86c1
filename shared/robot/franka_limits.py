"""Franka's documented joint motion limits, one frozen record per arm model.

A real Franka aborts the motion when its 1 kHz joint stream leaves these limits, so
whatever drives the simulated arm the way a Franka is driven must keep to the same
numbers. They are the manufacturer's, not the URDF's: a
URDF carries position and velocity limits only, never acceleration or jerk.

Source for the Panda (Franka Emika Robot, "FER"): Franka's FCI documentation, page "Robot
and interface specifications" (newer editions: "Control Interface Specification and Robot
Limits"), section "Limits for Panda" / "Limits for Franka Emika Robot (FER)", whose joint
velocity, acceleration and jerk limits are the "necessary conditions" of a joint stream;
libfranka's ``include/franka/rate_limiting.h`` carries the same numbers
(``kMaxJointJerk``, ``kMaxJointAcceleration`` and, before velocity limits became
position-dependent, ``kMaxJointVelocity``, each minus a 1e-3 margin).
The position and velocity limits equal those in example-robot-data's Panda URDF, the
model the IK and the sim load (a test checks it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.errors import ConfigError
from shared.robot.limits import ARM_DOF

Joint7 = tuple[float, float, float, float, float, float, float]


@dataclass(frozen=True)
class FrankaLimits:
    """Per-joint limits j1..j7 of one Franka arm model (rad, rad/s, rad/s², rad/s³)."""

    model: str
    lower_rad: Joint7
    upper_rad: Joint7
    velocity_rad_s: Joint7
    acceleration_rad_s2: Joint7
    jerk_rad_s3: Joint7

    def __post_init__(self) -> None:
        for name in ("lower_rad", "upper_rad", "velocity_rad_s", "acceleration_rad_s2", "jerk_rad_s3"):
            values = getattr(self, name)
            if len(values) != ARM_DOF or not all(math.isfinite(v) for v in values):
                raise ConfigError(f"{self.model}: {name} needs {ARM_DOF} finite values, got {values}")
        for name in ("velocity_rad_s", "acceleration_rad_s2", "jerk_rad_s3"):
            if min(getattr(self, name)) <= 0:
                raise ConfigError(f"{self.model}: {name} must be > 0, got {getattr(self, name)}")
        if any(lo >= hi for lo, hi in zip(self.lower_rad, self.upper_rad)):
            raise ConfigError(f"{self.model}: lower_rad must be below upper_rad")


PANDA = FrankaLimits(
    model="panda",
    lower_rad=(-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973),
    upper_rad=(2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973),
    velocity_rad_s=(2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61),
    acceleration_rad_s2=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
    jerk_rad_s3=(7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
)
"""Franka Emika Panda (FER), the arm example-robot-data models and the sim simulates."""

MODELS: dict[str, FrankaLimits] = {PANDA.model: PANDA}


def for_model(name: str) -> FrankaLimits:
    """The limits of the arm model ``name`` (case-insensitive)."""
    try:
        return MODELS[name.lower()]
    except KeyError:
        raise ConfigError(f"no Franka limits for model {name!r}; valid: {', '.join(sorted(MODELS))}") from None
