"""The driver's limits on connect: the configured model's (robot.model), narrowed by the robot and franky."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.franka.arm import connected_limits
from shared.errors import ConfigError
from shared.franka import ArmLimiter, LimiterConfig
from shared.robot.franka_limits import FR3, PANDA, FrankaModel

DT = 1.0 / 120.0


class _Limit:
    """franky's ``VectorDynamicsLimit``: a value that refuses more than its maximum."""

    def __init__(self, maximum) -> None:
        self.maximum = np.array(maximum, dtype=float)
        self.value = self.maximum.copy()

    def get(self) -> np.ndarray:
        return self.value.copy()

    def set(self, value) -> None:
        if np.any(np.asarray(value) > self.maximum + 1e-12):
            raise RuntimeError("cannot be greater than the maximum value")
        self.value = np.array(value, dtype=float)


class _Robot:
    """What the driver reads of a connected robot: franky 2.0 reports the Panda's dynamics
    limits (and caps at them) for any arm; the URDF is the one an FR3 serves."""

    def __init__(self, urdf: str) -> None:
        self.model_urdf = urdf
        self.fci_hostname = "127.0.0.2"
        self.joint_velocity_limit = _Limit(PANDA.velocity_rad_s)
        self.joint_acceleration_limit = _Limit(PANDA.acceleration_rad_s2)
        self.joint_jerk_limit = _Limit(PANDA.jerk_rad_s3)


def _fr3_urdf() -> str:
    franky_sim = pytest.importorskip("franky_sim")
    return (Path(franky_sim.__file__).parent / "assets" / "fr3_clean.urdf").read_text()


def test_an_fr3_is_driven_within_the_fr3_limits_and_franky_is_set_to_them():
    robot = _Robot(_fr3_urdf())
    limits = connected_limits(robot, FrankaModel.FR3, FR3)
    # positions: the FR3 datasheet's (its served URDF is wider), not the Panda's
    assert limits.lower_rad == FR3.lower_rad and limits.upper_rad == FR3.upper_rad
    # velocity: the FR3's, within franky's cap (the Panda's, which franky refuses to exceed)
    np.testing.assert_allclose(limits.velocity_rad_s, np.minimum(FR3.velocity_rad_s, PANDA.velocity_rad_s))
    # acceleration and jerk: the FR3's 10 rad/s^2 and 5000 rad/s^3, where the Panda's would allow up to 20 / 10000
    np.testing.assert_allclose(limits.acceleration_rad_s2, np.minimum(FR3.acceleration_rad_s2, PANDA.acceleration_rad_s2))
    assert max(limits.acceleration_rad_s2) == 10.0 and max(limits.jerk_rad_s3) == 5000.0
    # franky's own motion generator shapes the stream with the same numbers
    np.testing.assert_allclose(robot.joint_velocity_limit.get(), limits.velocity_rad_s)
    np.testing.assert_allclose(robot.joint_acceleration_limit.get(), limits.acceleration_rad_s2)
    np.testing.assert_allclose(robot.joint_jerk_limit.get(), limits.jerk_rad_s3)
    with pytest.raises(ConfigError, match="is a fr3, but robot.model is panda"):
        connected_limits(_Robot(_fr3_urdf()), FrankaModel.PANDA, PANDA)


def test_the_limiter_clips_to_the_fr3_limits_it_was_seeded_with():
    """A command beyond the FR3's range (inside the Panda's) and a jump: the reference stays
    within the FR3's position range and its acceleration, not the Panda's."""
    limits = connected_limits(_Robot(_fr3_urdf()), FrankaModel.FR3, FR3)
    config = LimiterConfig()
    limiter = ArmLimiter(PANDA, config)  # the table it starts from does not matter: the connected arm's does
    q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.8, 0.5])
    limiter.reset(q0, 0.0, limits=limits)
    target = q0.copy()
    target[3] = -0.1  # inside the Panda's joint 4 range (-0.0698), beyond the FR3's (-0.1518)
    target[0] = 2.8  # inside the Panda's joint 1 range (2.8973), beyond the FR3's (2.7437)
    previous = np.zeros(7)
    for i in range(1, 600):
        limiter.command(target, i * DT)
        setpoint = limiter.step(i * DT, limiter._q[:7])  # noqa: SLF001 (an arm that tracks its reference)
        assert np.all(np.abs(setpoint.v_ref - previous) <= np.array(limits.acceleration_rad_s2) * 0.5 * DT + 1e-9)
        assert np.all(np.abs(setpoint.v_ref) <= np.array(limits.velocity_rad_s) * 0.5 + 1e-9)
        previous = setpoint.v_ref
    assert limiter.counts[0].clipped_position > 0
    np.testing.assert_allclose(setpoint.q_ref[[0, 3]], [FR3.upper_rad[0], FR3.upper_rad[3]], atol=1e-3)
