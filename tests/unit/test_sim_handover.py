"""A whole handover in physics, scripted without the bus, and the drops that can end one."""

from __future__ import annotations

import numpy as np
import pytest

from shared.sim import Simulator
from shared.sim.holding import holding_posture
from shared.receiver_palm import RECEIVER_PALM_HALF_M

OPEN_M = [0.08, 0.08]
PALM_HALF_Y_M = RECEIVER_PALM_HALF_M[1]
PALM_FORWARD_M = 0.09  # palms take the object's receiver-side half, clear of the robot's fingers


def _palms(center_m: np.ndarray, half_width_m: float, gap_m: float, forward_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Receiver palm centres beside the object. The person faces the robot (looks along -x),
    so the receiver's left hand is on the robot's right (-y)."""
    y = half_width_m + PALM_HALF_Y_M + gap_m
    return center_m + [forward_m, -y, 0.0], center_m + [forward_m, y, 0.0]


def _run(sim: Simulator, seconds: float, dt_s: float = 0.02):
    """Step in small increments and return every state (drop checks see the whole path)."""
    return [sim.step(dt_s) for _ in range(round(seconds / dt_s))]


def _receiver_reaches(sim: Simulator, center: np.ndarray, half_width_m: float, final_gap_m: float) -> list:
    """Palms come from the receiver's side, then close onto the object's sides."""
    states = []
    for a in np.linspace(0.0, 1.0, 40):
        sim.set_receiver_hands(*_palms(center, half_width_m, 0.03, PALM_FORWARD_M + 0.6 * (1 - a)))
        states += _run(sim, 0.02)
    for a in np.linspace(0.0, 1.0, 25):
        sim.set_receiver_hands(*_palms(center, half_width_m, 0.03 + a * (final_gap_m - 0.03), PALM_FORWARD_M))
        states += _run(sim, 0.02)
    return states


@pytest.mark.parametrize("name", ["stool", "clothes"])
def test_scripted_handover_passes_the_object_to_the_receiver(name: str) -> None:
    sim = Simulator()
    start = sim.reset(name)
    center, half_width = start.object_pos_m.copy(), sim.obj.half_extents_m[1]
    q_hold = start.q.copy()

    states = _receiver_reaches(sim, center, half_width, final_gap_m=0.002)
    assert states[0].object_held_by_receiver == (False, False)
    assert states[-1].object_held_by_receiver == (True, True)
    assert states[-1].receiver_holds and states[-1].robot_holds

    sim.apply_command(q_hold, OPEN_M)
    states += _run(sim, 0.4)
    assert states[-1].object_held_by_robot == (False, False)
    assert states[-1].gripper.min() > 0.07

    q_away = holding_posture(sim.scene, grip_width_m=sim.obj.grip_width_m + 0.3, center_m=center - [0.15, 0, 0])
    for a in np.linspace(0.0, 1.0, 50):
        sim.apply_command((1 - a) * q_hold + a * q_away, OPEN_M)
        states += _run(sim, 0.02)
    states += _run(sim, 0.5)

    final = states[-1]
    assert not any(s.object_dropped for s in states)
    assert final.object_held_by_receiver == (True, True)
    assert final.grip_width_m > sim.obj.grip_width_m + 0.25  # the robot really retreated
    assert np.linalg.norm(final.object_pos_m - center) < 0.01  # still where the receiver holds it

    sim.set_receiver_hands(*_palms(center, half_width, 0.002, PALM_FORWARD_M), grasping=False)
    after = _run(sim, 1.0)
    assert after[-1].object_held_by_receiver == (False, False)
    assert after[-1].object_dropped
    assert after[-1].object_pos_m[2] < center[2] - 0.5


def test_one_palm_alone_does_not_take_the_object() -> None:
    sim = Simulator()
    start = sim.reset("stool")
    center, half_width = start.object_pos_m.copy(), sim.obj.half_extents_m[1]
    left, _ = _palms(center, half_width, 0.002, PALM_FORWARD_M)
    far_right = center + [PALM_FORWARD_M, half_width + 0.2, 0.0]
    sim.set_receiver_hands(left, far_right)
    state = _run(sim, 0.2)[-1]
    assert state.object_held_by_receiver == (False, False)


def test_robot_opening_with_nobody_there_drops_the_object() -> None:
    sim = Simulator()
    start = sim.reset("dishes")
    sim.apply_command(start.q, OPEN_M)
    states = _run(sim, 0.6)
    assert states[-1].object_held_by_robot == (False, False)
    assert states[-1].object_dropped


def test_closing_again_far_from_the_fallen_object_grasps_nothing() -> None:
    """Attachment needs contact: a closed gripper alone never holds (press grasp: it falls)."""
    sim = Simulator()
    start = sim.reset("stool")
    sim.apply_command(start.q, OPEN_M)
    _run(sim, 1.0)
    sim.apply_command(start.q, [0.0, 0.0])
    state = _run(sim, 0.3)[-1]
    assert state.object_held_by_robot == (False, False)
    assert state.object_dropped
