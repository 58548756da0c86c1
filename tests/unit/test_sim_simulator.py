"""The simulator step object: servo tracking, holding, input hygiene, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from shared.errors import ConfigError
from shared.robot import rest_posture
from shared.sim import Simulator


@pytest.fixture(scope="module")
def sim() -> Simulator:
    return Simulator()


def test_servos_track_a_commanded_posture(sim: Simulator) -> None:
    sim.reset("router")
    target = rest_posture()
    assert np.max(np.abs(sim.state().q - target)) > 0.1  # a real move, not a no-op
    sim.apply_command(target, [0.08, 0.08])  # let go of the object so only the arms move
    state = sim.step(1.0)
    assert np.max(np.abs(state.q - target)) < 0.01
    assert np.max(np.abs(state.qd)) < 0.05
    np.testing.assert_allclose(state.gripper, [0.08, 0.08], atol=2e-3)


def _ramp(sim: Simulator, speed_rad_s: float, *, jitter: bool = False) -> tuple[float, float]:
    """(largest tracking error, largest joint speed) while 50 Hz commands move four joints
    at ``speed_rad_s``. ``jitter``: every fifth command comes a tick late, with the next."""
    q0 = sim.reset("book").q
    direction = np.zeros(14)
    direction[[0, 3, 7, 10]] = 1.0
    lags, speeds, late = [], [], None
    for k in range(1, 26):
        q = q0 + direction * speed_rad_s * k * 0.02
        if jitter and k % 5 == 0:
            late = q
        else:
            for command in ([late, q] if late is not None else [q]):
                sim.apply_command(command, [0.08, 0.08])  # released: the arms move free of the object
            late = None
        state = sim.step(0.02)
        lags.append(float(np.max(np.abs(state.q - q))))
        speeds.append(float(np.max(np.abs(state.qd))))
    return max(lags[5:]), max(speeds[5:])  # past the start-up transient


def test_servos_track_a_moving_command_with_velocity_feedforward() -> None:
    from shared.sim import SimConfig

    feedforward = SimConfig(velocity_feedforward=True)
    with_ff, _ = _ramp(Simulator(feedforward), 0.4)
    without, _ = _ramp(Simulator(), 0.4)  # the default
    assert without == pytest.approx(0.1 * 0.4, rel=0.2)  # a PD servo trails by kv/kp x speed
    assert with_ff < 0.005
    # a late command and the next arriving together are played in turn, not rushed
    lag, top_speed = _ramp(Simulator(feedforward), 0.4, jitter=True)
    assert top_speed < 1.25 * 0.4
    assert lag < 0.4 * 0.02 + 0.005  # at most a period behind


def test_robot_holds_the_heaviest_object_rigidly(sim: Simulator) -> None:
    start = sim.reset("dishes")
    assert sim.obj.mass_kg == pytest.approx(1.61)
    assert start.object_held_by_robot == (True, True)
    for _ in range(20):  # 2 s in 0.1 s steps, checking throughout
        state = sim.step(0.1)
        assert not state.object_dropped
        assert state.object_held_by_robot == (True, True)
        assert abs(state.grip_width_m - start.grip_width_m) < 1e-3
    assert np.linalg.norm(state.object_pos_m - start.object_pos_m) < 5e-3
    assert state.time_s == pytest.approx(2.0)


def test_object_starts_between_the_tcps(sim: Simulator) -> None:
    state = sim.reset("book")
    midpoint = 0.5 * (state.hands["left"] + state.hands["right"])
    np.testing.assert_allclose(state.object_pos_m, midpoint, atol=1e-9)
    assert state.grip_width_m == pytest.approx(sim.obj.grip_width_m, abs=1e-3)
    np.testing.assert_allclose(state.gripper, [sim.obj.size_m[2]] * 2, atol=1e-9)  # fingers on its faces
    assert np.linalg.norm(state.hands_quat_wxyz["left"]) == pytest.approx(1.0)


def test_non_finite_and_malformed_commands_are_ignored_and_counted(sim: Simulator) -> None:
    start = sim.reset("book")
    bad_q = start.q.copy()
    bad_q[3] = np.nan
    assert not sim.apply_command(bad_q, [0.0, 0.0])
    assert not sim.apply_command(start.q[:7], [0.0, 0.0])
    assert not sim.apply_command(start.q, [0.0, float("inf")])
    assert not sim.apply_command("garbage", [0.0, 0.0])
    assert not sim.set_receiver_hands([np.nan, 0.0, 1.0], [0.5, 0.2, 1.0])
    state = sim.step(0.2)
    assert state.rejected_commands == 4
    assert state.rejected_receiver == 1
    assert state.object_held_by_robot == (True, True)  # the hold command stands
    assert np.max(np.abs(state.q - start.q)) < 0.01


def test_out_of_limit_commands_are_clamped_and_counted(sim: Simulator) -> None:
    start = sim.reset("book")
    q = start.q.copy()
    q[3] = 5.0  # joint 4 upper limit is -0.0698 rad
    assert sim.apply_command(q, [0.0, -1.0])
    state = sim.state()
    assert state.clamped_commands == 1
    index = sim.scene.index
    assert sim.data.ctrl[index.arm_actuators[3]] == pytest.approx(index.arm_upper_rad[3])
    assert sim.data.ctrl[index.gripper_actuators[1]] == 0.0


def test_same_inputs_give_the_same_trajectory() -> None:
    runs = []
    for _ in range(2):
        sim = Simulator()
        state = sim.reset("clothes")
        q = state.q + 0.02
        sim.apply_command(q, [0.0, 0.0])
        sim.set_receiver_hands([0.9, -0.3, 1.0], [0.9, 0.3, 1.0])
        final = sim.step(0.5)
        runs.append((final.q, final.object_pos_m, final.object_quat_wxyz))
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)


def test_reset_refuses_a_q0_that_does_not_hold_the_object(sim: Simulator) -> None:
    with pytest.raises(ConfigError, match="apart"):
        sim.reset("book", q0=rest_posture())  # rest TCPs are 0.36 m apart, the book needs 0.216
    with pytest.raises(ConfigError, match="14 finite"):
        sim.reset("book", q0=np.full(14, np.nan))
    with pytest.raises(ConfigError, match="valid:"):
        sim.reset("teapot")


def test_step_duration_must_be_positive(sim: Simulator) -> None:
    sim.reset("book")
    with pytest.raises(ConfigError):
        sim.step(0.0)


def test_servo_ramp_stops_at_the_last_command_and_respects_the_velocity_limit() -> None:
    from shared.sim.servo_reference import ServoReference

    reference = ServoReference(np.zeros(1), 0.0, period_s=0.02, kv_over_kp_s=np.array([0.1]),
                               velocity_limit_rad_s=np.array([2.0]), feedforward=True)
    reference.command(np.array([0.02]), 0.0)  # 1 rad/s over one period
    assert reference.ctrl(0.01)[0] == pytest.approx(0.01 + 0.1 * 1.0)  # halfway, plus kv/kp x velocity
    assert reference.ctrl(0.05)[0] == pytest.approx(0.02)  # no further command: it stops, no push on
    reference.command(np.array([1.02]), 1.0)  # 1 rad in 20 ms would be 50 rad/s: takes 0.5 s instead
    assert reference.ctrl(1.25)[0] == pytest.approx(0.52 + 0.1 * 2.0)
    assert reference.ctrl(2.0)[0] == pytest.approx(1.02)
