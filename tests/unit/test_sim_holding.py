"""The holding posture a handover starts from: the hold, and a start the pipeline's IK keeps."""

from __future__ import annotations

import numpy as np
import pytest

from shared.kinematics import BimanualIK, IkConfig
from shared.objects import get_object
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
