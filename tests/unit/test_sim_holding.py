"""The holding posture a handover starts from: the hold, and a start the pipeline's IK keeps."""

from __future__ import annotations

import numpy as np
import pytest

from shared.errors import ConfigError
from shared.kinematics import BimanualIK, IkConfig
from shared.objects import get_object
from shared.robot import rest_posture
from shared.robot.posture import configured_rest_posture
from shared.sim.config import SimConfig
from shared.sim.holding import holding_posture
from shared.sim.scene import build_scene

RATE_HZ = 120.0
HOLDS = [("clothes", (0.29, 0.0, 1.0)),  # the default hold centre
         ("clothes", (0.2515, 0.0077, 0.8753)),  # where P11_P12's giver held the clothes: low and close
         ("laptop", (0.29, 0.0, 1.0))]


@pytest.fixture(scope="module")
def ik() -> BimanualIK:
    return BimanualIK(IkConfig())


@pytest.mark.parametrize(("name", "center"), HOLDS)
def test_the_pipelines_ik_holding_still_keeps_the_holding_posture(ik: BimanualIK, name: str,
                                                                  center: tuple[float, float, float]) -> None:
    """Asked to hold the hands where they are, the IK barely moves the joints. Started off the
    posture its rest pull settles to (the plain damped least squares from rest), it turned
    joints 1 and 3 against each other by 0.42-0.57 rad in the first 0.5 s, the joint speed a
    reach then lacked."""
    obj = get_object(name)
    q_hold = holding_posture(build_scene(SimConfig(), obj), grip_width_m=obj.grip_width_m, center_m=np.array(center))
    left, right = ik.tcp_positions(q_hold)
    assert np.linalg.norm(left - right) == pytest.approx(obj.grip_width_m, abs=2e-3)
    assert 0.5 * (left + right) == pytest.approx(np.array(center), abs=2e-3)

    ik.reset()
    ik.hold(q_hold)
    q = q_hold.copy()
    for _ in range(round(0.5 * RATE_HZ)):
        q = ik.step(left, right, left - right, q, 1.0 / RATE_HZ).q
    assert np.abs(q - q_hold).max() < 0.01


def _other_rest() -> np.ndarray:
    """A rest posture a lab might configure: the elbows turned 0.3 rad further out (joint 3
    of each arm, mirrored), far enough along the self-motion that settling matters."""
    rest = rest_posture()
    rest[2] += 0.3
    rest[9] -= 0.3
    return rest


def test_the_holding_posture_settles_toward_the_configured_rest_posture() -> None:
    """With ``ik.rest_posture_rad`` changed, the hold settles toward that posture, which an IK
    with the same rest keeps; the hold settled toward the default rest it would swing away
    from, as the unsettled hold swung before (the check could fail)."""
    other = _other_rest()
    tree = {"ik": {"rest_posture_rad": other.tolist()}}
    assert configured_rest_posture(tree) == pytest.approx(other)
    assert configured_rest_posture({}) == pytest.approx(rest_posture())
    ik = BimanualIK(IkConfig(rest_posture_rad=tuple(other.tolist())))
    obj, center = get_object("clothes"), np.array([0.29, 0.0, 1.0])
    scene = build_scene(SimConfig(), obj)
    drift = {}
    for name, rest in (("configured", other), ("default", None)):
        q_hold = holding_posture(scene, grip_width_m=obj.grip_width_m, center_m=center, rest_rad=rest)
        left, right = ik.tcp_positions(q_hold)
        ik.reset()
        ik.hold(q_hold)
        q = q_hold.copy()
        for _ in range(round(0.5 * RATE_HZ)):
            q = ik.step(left, right, left - right, q, 1.0 / RATE_HZ).q
        drift[name] = float(np.abs(q - q_hold).max())
    assert drift["configured"] < 0.01
    assert drift["default"] > 0.05


def test_a_malformed_rest_posture_is_a_clear_error() -> None:
    with pytest.raises(ConfigError, match="ik.rest_posture_rad needs 14 finite angles"):
        configured_rest_posture({"ik": {"rest_posture_rad": [0.0] * 13}})
    with pytest.raises(ConfigError, match="14 finite angles"):
        configured_rest_posture({"ik": {"rest_posture_rad": [float("nan")] * 14}})
