"""The simulator step object: arms that follow the joint generator, holding, input hygiene,
determinism. The generator itself: tests/unit/test_sim_joint_generator.py."""

from __future__ import annotations

import numpy as np
import pytest

from shared.errors import ConfigError
from shared.robot import rest_posture
from shared.robot.franka_limits import PANDA
from shared.sim import SimConfig, Simulator


@pytest.fixture(scope="module")
def sim() -> Simulator:
    return Simulator()


def test_servos_reach_a_commanded_posture_within_franka_s_limits(sim: Simulator) -> None:
    sim.reset("router")
    target = rest_posture()
    assert np.max(np.abs(sim.state().q - target)) > 0.1  # a real move, not a no-op
    sim.apply_command(target, [0.08, 0.08])  # let go of the object so only the arms move
    # a far posture is reached as fast as the joint generator allows, not in one lurch
    fastest_s = float(np.max(np.abs(target - sim.state().q) / np.tile(PANDA.velocity_rad_s, 2)))
    speeds = [np.abs(sim.step(0.01).qd) for _ in range(round(fastest_s / 0.01) + 100)]
    state = sim.state()
    assert np.max(np.abs(state.q - target)) < 0.01
    assert np.max(np.abs(state.qd)) < 0.05
    np.testing.assert_allclose(state.gripper, [0.08, 0.08], atol=2e-3)
    assert np.max(np.array(speeds) / np.tile(PANDA.velocity_rad_s, 2)) < 1.02  # the servos keep up, no more


RAMP_JOINTS = [0, 3, 7, 10]  # shoulders and elbows of both arms


def _ramp(sim: Simulator, speed_rad_s: float, period_s: float, *, late_every: int = 0,
          duration_s: float = 0.6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Joint commands on a ramp at ``speed_rad_s``, one per control period as the sim
    service delivers them (``late_every``: every n-th arrives a period late, with the
    next), then none. Returns the times, the measured q and qd, every physics step."""
    q0 = sim.reset("book").q
    direction = np.zeros(14)
    direction[RAMP_JOINTS] = 1.0
    times, qs, qds, late, k = [], [], [], None, 0
    while sim.state().time_s < duration_s + 0.3:
        if sim.state().time_s >= (k + 1) * period_s - 1e-9 and (k + 1) * period_s <= duration_s + 1e-9:
            k += 1
            q = q0 + direction * speed_rad_s * k * period_s
            if late_every and k % late_every == 0:
                late = q
            else:
                for command in ([late, q] if late is not None else [q]):
                    sim.apply_command(command, [0.08, 0.08])  # released: the arms move free of the object
                late = None
        state = sim.step(0.001)
        times.append(state.time_s)
        qs.append(state.q)
        qds.append(state.qd)
    return np.array(times), np.array(qs), np.array(qds)


@pytest.mark.parametrize("period_s", [0.02, 1 / 120])
def test_measured_joints_follow_a_moving_command_within_10_ms(period_s: float) -> None:
    speed = 0.4
    times, q, _ = _ramp(Simulator(SimConfig(command_period_s=period_s)), speed, period_s)  # as the service sets it
    ramp = q[0, RAMP_JOINTS] + speed * times[:, None]  # through every command, at its time
    settled = (times > 0.2) & (times < 0.6)
    # the lag that best aligns the measured joints with the commanded ramp (least squares)
    lag_s = float(np.mean(ramp[settled] - q[settled][:, RAMP_JOINTS]) / speed)
    print(f"measured lag behind a {speed} rad/s ramp at {1 / period_s:.0f} Hz commands: {lag_s * 1e3:.2f} ms")
    assert abs(lag_s) <= 0.010
    residual = ramp[settled] - speed * lag_s - q[settled][:, RAMP_JOINTS]
    assert np.max(np.abs(residual)) < 0.1 * speed * 0.010  # a steady follow, not an average of swings
    # and when the commands stop the arm comes to rest at the last one
    np.testing.assert_allclose(q[-1, RAMP_JOINTS], q[0, RAMP_JOINTS] + speed * 0.6, atol=2e-3)


def test_a_late_command_is_no_burst_on_the_physical_joints(sim: Simulator) -> None:
    speed = 0.4
    times, _, qd = _ramp(sim, speed, 0.02, late_every=5)
    settled = (times > 0.2) & (times < 0.6)
    joint_speed = qd[settled][:, RAMP_JOINTS]
    assert np.min(joint_speed) > 0.95 * speed  # the generator bridges a late command
    assert np.max(joint_speed) < 1.05 * speed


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
    assert sim.apply_command(q, [0.08, -1.0])  # the left hand lets go, so its arm is free
    state = sim.state()
    assert state.clamped_commands == 1
    index = sim.scene.index
    assert sim.data.ctrl[index.gripper_actuators[1]] == 0.0
    state = sim.step(2.0)  # the joint goes to its limit (in ~1.2 s at 2.175 rad/s), not toward 5 rad
    assert state.q[3] == pytest.approx(index.arm_upper_rad[3], abs=0.01)
    assert state.q[3] <= index.arm_upper_rad[3] + 1e-3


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


@pytest.mark.parametrize("period_s", [0.02, 1 / 120])
def test_a_held_object_moved_at_human_pace_keeps_its_grip(period_s: float) -> None:
    """Grip-consistent joint commands (both hands solved for the object's width at every
    slot) on a minimum-jerk move of 0.16 m in 0.8 s, peak hand speed ~0.4 m/s: the joint
    generator, the servos and the welds together keep the grip width within 0.5 mm, so a
    larger strain in the closed loop comes from the commands, not from the arms."""
    import mujoco

    from shared.sim.holding import _solve_arm

    sim = Simulator(SimConfig(command_period_s=period_s))
    start = sim.reset("book")
    width, solver = sim.obj.grip_width_m, mujoco.MjData(sim.model)
    center0, q, peak_mps, worst_m = np.array(sim.config.hold_center_m), start.q.copy(), 0.0, 0.0
    for k in range(1, round(1.0 / period_s)):
        s = min(k * period_s / 0.8, 1.0)
        center = center0 + np.array([0.15, 0.0, 0.05]) * (10 * s**3 - 15 * s**4 + 6 * s**5)
        for side, sign in ((0, 1.0), (1, -1.0)):  # TCPs w/2 either side, approach axes facing
            q[7 * side:7 * side + 7], residual_m, _ = _solve_arm(
                sim.scene, solver, q, side, center + [0.0, sign * width / 2, 0.0], np.array([0.0, -sign, 0.0]))
            assert residual_m < 1e-3
        before = sim.state().hands["left"]
        sim.apply_command(q, [0.0, 0.0])
        state = sim.step(period_s)
        peak_mps = max(peak_mps, float(np.linalg.norm(state.hands["left"] - before)) / period_s)
        worst_m = max(worst_m, abs(state.grip_width_m - width))
    assert state.object_held_by_robot == (True, True) and not state.object_dropped
    assert peak_mps > 0.3  # a real move at about human pace
    np.testing.assert_allclose(state.hands["left"][[0, 2]], (center0 + [0.15, 0.0, 0.05])[[0, 2]], atol=2e-3)
    assert worst_m < 0.5e-3
