"""The arms' joint generator: whatever the command stream does, the 1 kHz reference stays
within Franka's limits, follows a ramp without lag and comes to rest at the last command.

Limits are checked on the generator's sampled output itself: finite differences of the
positions at 1 kHz (each a weighted mean of the true derivative, so bounded by the same
limit), not the velocities it reports.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.errors import ConfigError
from shared.robot import MountConfig, arm_joint_limits, bimanual_urdf
from shared.robot.franka_limits import PANDA, FrankaLimits, for_model
from shared.sim.joint_generator import JointGenerator, extrapolation_horizon_s

CYCLE_S = 0.001
PERIOD_S = 0.02  # 50 Hz commands (control.rate_hz today); 120 Hz below where it matters
Q0 = np.tile([0.0, -0.3, 0.0, -1.8, 0.0, 1.5, 0.8], 2)
MOVING = [0, 1, 3, 7, 8, 10]  # shoulder and elbow joints of both arms
LOWER, UPPER = (np.tile(v, 2) for v in (PANDA.lower_rad, PANDA.upper_rad))
LIMITS = {
    "velocity": np.tile(PANDA.velocity_rad_s, 2),
    "acceleration": np.tile(PANDA.acceleration_rad_s2, 2),
    "jerk": np.tile(PANDA.jerk_rad_s3, 2),
}

Commands = Callable[[int], list[np.ndarray]]
"""For a cycle, the commands that arrive just before it (usually none)."""


def _run(commands: Commands, cycles: int, *, period_s: float = PERIOD_S) -> np.ndarray:
    """Positions (cycles + 1, 14) of a generator fed ``commands``, the start included."""
    generator = JointGenerator(Q0, limits=PANDA, cycle_s=CYCLE_S, command_period_s=period_s)
    positions = [generator.sample.position_rad]
    for cycle in range(cycles):
        for q in commands(cycle):
            generator.command(q)
        positions.append(generator.update().position_rad)
    return np.array(positions)


def _assert_within_limits(positions: np.ndarray) -> None:
    assert np.all(positions >= LOWER - 1e-9) and np.all(positions <= UPPER + 1e-9)
    for order, name in enumerate(("velocity", "acceleration", "jerk"), start=1):
        derivative = np.diff(positions, n=order, axis=0) / CYCLE_S**order
        worst = float(np.max(np.abs(derivative) / LIMITS[name]))
        assert worst <= 1.0 + 1e-6, f"{name} at {worst:.4f} x its limit"


def _ramp(velocity_rad_s: float, *, period_s: float = PERIOD_S, until_s: float = 1.0,
          drop: Callable[[int], bool] = lambda k: False, late: Callable[[int], bool] = lambda k: False
          ) -> tuple[Commands, np.ndarray]:
    """Commands on a ramp of ``velocity_rad_s`` in the MOVING joints, one per period (on the
    cycle grid, as the sim delivers them) up to ``until_s``; command k is left out when
    ``drop(k)``, held back to arrive with the next when ``late(k)``. Also the direction."""
    direction = np.zeros(14)
    direction[MOVING] = 1.0
    per_cycle: dict[int, list[np.ndarray]] = {}
    waiting: list[np.ndarray] = []
    for k in range(1, round(until_s / period_s) + 1):
        q = Q0 + direction * velocity_rad_s * k * period_s
        if drop(k):
            continue
        waiting.append(q)
        if not late(k):
            per_cycle[round(k * period_s / CYCLE_S)] = waiting
            waiting = []
    return (lambda cycle: per_cycle.get(cycle, [])), direction


def _ramp_path(direction: np.ndarray, velocity_rad_s: float, cycles: int = 1000) -> np.ndarray:
    """Where a ramp of ``velocity_rad_s`` along ``direction`` is at each cycle (cycles + 1, 14)."""
    return Q0 + np.outer(np.arange(cycles + 1) * CYCLE_S, direction * velocity_rad_s)


def test_panda_limits_are_franka_s_and_agree_with_the_urdf() -> None:
    assert for_model("Panda") is PANDA
    assert PANDA.velocity_rad_s == (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)
    assert PANDA.acceleration_rad_s2 == (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)
    assert PANDA.jerk_rad_s3 == (7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0)
    urdf = arm_joint_limits(bimanual_urdf(MountConfig()), MountConfig())  # the modelled arm
    np.testing.assert_allclose(urdf.lower, LOWER)
    np.testing.assert_allclose(urdf.upper, UPPER)
    np.testing.assert_allclose(urdf.velocity, LIMITS["velocity"])
    with pytest.raises(ConfigError, match="valid: fr3, panda"):
        for_model("ur5")
    with pytest.raises(ConfigError, match="jerk"):
        FrankaLimits("bad", PANDA.lower_rad, PANDA.upper_rad, PANDA.velocity_rad_s,
                     PANDA.acceleration_rad_s2, (0.0,) * 7)


def test_a_step_is_reached_together_on_a_straight_joint_line() -> None:
    step = Q0.copy()
    step[MOVING] += [0.3, -0.2, 0.5, -0.1, 0.25, 0.4]
    positions = _run(lambda cycle: [step] if cycle == 0 else [], 1500)
    _assert_within_limits(positions)
    np.testing.assert_allclose(positions[-1], step, atol=1e-9)
    # phase-synchronised: every joint is the same fraction of its way at every cycle
    fraction = (positions - Q0)[:, MOVING] / (step - Q0)[MOVING]
    assert np.max(np.ptp(fraction, axis=1)) < 1e-6
    arrived = [int(np.argmax(np.abs(positions[:, j] - step[j]) < 1e-9)) for j in MOVING]
    assert max(arrived) - min(arrived) <= 1


@pytest.mark.parametrize("period_s", [PERIOD_S, 1 / 120])  # at 120 Hz they land 8 or 9 cycles apart
def test_a_ramp_is_followed_without_lag(period_s: float) -> None:
    commands, direction = _ramp(0.4, period_s=period_s, until_s=1.0)
    positions = _run(commands, 1000, period_s=period_s)
    _assert_within_limits(positions)
    ramp = _ramp_path(direction, 0.4)
    settled = slice(300, 1001)  # after the start from rest
    assert np.max(np.abs(positions[settled] - ramp[settled])) < 1e-6


FAULTS = {
    "late": {"late": lambda k: k % 5 == 0},  # every fifth arrives a period late, with the next
    "missing": {"drop": lambda k: k % 5 == 0},
    "two late": {"late": lambda k: k % 7 in (0, 1)},  # two in a row: the extrapolation runs out
    "two missing": {"drop": lambda k: k % 7 in (0, 1)},
}


@pytest.mark.parametrize("period_s", [PERIOD_S, 1 / 120])
@pytest.mark.parametrize("fault", FAULTS)
def test_a_late_or_missing_command_is_neither_a_stop_nor_a_burst(period_s: float, fault: str) -> None:
    commands, direction = _ramp(0.4, period_s=period_s, until_s=1.0, **FAULTS[fault])
    positions = _run(commands, 1000, period_s=period_s)
    _assert_within_limits(positions)
    settled = slice(300, 950)
    if fault in ("late", "missing"):  # one command: the extrapolation bridges it, the ramp goes on unchanged
        ramp = _ramp_path(direction, 0.4)
        assert np.max(np.abs(positions[settled] - ramp[settled])) < 1e-6
    speed = np.diff(positions[settled, MOVING], axis=0) / CYCLE_S
    assert np.min(speed) > 0.75 * 0.4  # slows while two commands are overdue, never stops
    assert np.max(speed) < 1.25 * 0.4  # and catches up without a rush


def test_at_1_khz_commands_in_bursts_are_still_one_stream() -> None:
    """At 1 kHz a loaded cell's jitter is several periods: commands held back and arriving
    six at a time (the newest on time) are followed as if they came one by one, because the
    extrapolation bridges the gaps (``EXTRAPOLATION_MIN_S``; 2.5 periods are 2.5 ms there)."""
    period_s = 0.001
    commands, direction = _ramp(0.4, period_s=period_s, until_s=1.0, late=lambda k: k % 6 != 0)
    positions = _run(commands, 1000, period_s=period_s)
    _assert_within_limits(positions)
    ramp = _ramp_path(direction, 0.4)
    settled = slice(300, 1001)
    assert np.max(np.abs(positions[settled] - ramp[settled])) < 1e-6


def _curve(t_s: np.ndarray) -> np.ndarray:
    """A smooth 14-joint path from Q0: sinusoids up to 0.8 rad/s and 4.6 rad/s²."""
    rng = np.random.default_rng(0)
    omega, phase, amplitude = rng.uniform(2, 6, 14), rng.uniform(0, 6, 14), rng.uniform(0.05, 0.15, 14)
    return Q0 + amplitude * (np.sin(np.outer(t_s, omega) + phase) - np.sin(phase))


@pytest.mark.parametrize(("late_share", "within_rad"), [(0.0, 2.5e-3), (0.2, 1e-2)])
def test_a_curved_stream_is_followed_along_its_path(late_share: float, within_rad: float) -> None:
    """What keeps a held object's grip: the reference stays on the commanded joint path
    (measured as the distance to its nearest point), also when commands come late."""
    late = np.random.default_rng(1).random(100) < late_share
    schedule: dict[int, list[np.ndarray]] = {}
    waiting: list[np.ndarray] = []
    for k in range(1, 100):
        waiting.append(_curve(np.array([k * PERIOD_S]))[0])
        if not late[k]:
            schedule[round(k * PERIOD_S / CYCLE_S)] = waiting
            waiting = []
    positions = _run(lambda cycle: schedule.get(cycle, []), 2000)
    _assert_within_limits(positions)
    path = _curve(np.arange(0.0, 2.1, 2e-4))
    deviation = [np.min(np.linalg.norm(path[max(0, 5 * i - 400):5 * i + 150] - positions[i], axis=1))
                 for i in range(300, 1950)]
    assert max(deviation) < within_rad


def test_when_commands_stop_the_arm_comes_to_rest_at_the_last_one() -> None:
    speed = 0.4
    commands, direction = _ramp(speed, until_s=0.5)
    positions = _run(commands, 1000)
    _assert_within_limits(positions)
    last = Q0 + direction * speed * 0.5
    np.testing.assert_allclose(positions[-200:], np.tile(last, (200, 1)), atol=1e-9)  # still, there
    # it ran on no further than the extrapolation plus a jerk-limited stop, all joints
    # together (at the rate the slowest of them allows), so the stop is on the stream's line
    a, j = np.min(LIMITS["acceleration"][MOVING]), np.min(LIMITS["jerk"][MOVING])
    reach = speed * extrapolation_horizon_s(PERIOD_S) + speed**2 / (2 * a) + speed * a / (2 * j)
    overshoot = np.max(positions[:, MOVING] - last[MOVING], axis=0)
    assert np.all(overshoot <= reach)
    assert np.ptp(overshoot) < 1e-6


def test_a_jump_request_becomes_a_move_within_the_limits() -> None:
    jump = Q0.copy()
    jump[MOVING] += [1.2, 0.9, -1.0, -1.2, 0.6, 1.0]
    positions = _run(lambda cycle: [jump] if cycle == 100 else [], 2500)
    _assert_within_limits(positions)
    np.testing.assert_allclose(positions[:101], np.tile(Q0, (101, 1)))  # nothing before it
    np.testing.assert_allclose(positions[-1], jump, atol=1e-9)
    # a jump is no stream: not extrapolated, no joint passes it, all on one joint line
    way = (positions - Q0)[:, MOVING] / (jump - Q0)[MOVING]
    assert np.all(np.diff(way, axis=0) >= -1e-12) and np.max(way) <= 1.0 + 1e-12
    assert np.max(np.ptp(way, axis=1)) < 1e-6
    top_speed = np.max(np.abs(np.diff(positions, axis=0)) / CYCLE_S / LIMITS["velocity"])
    assert top_speed > 0.95  # as fast as the joints allow, no faster


def test_a_ramp_into_a_joint_limit_stops_at_it() -> None:
    direction = np.zeros(14)
    direction[3] = 1.0  # left elbow toward its upper limit, -0.0698 rad
    commands = {round(k * PERIOD_S / CYCLE_S): [np.minimum(Q0 + direction * 1.5 * k * PERIOD_S, UPPER)]
                for k in range(1, 100)}
    positions = _run(lambda cycle: commands.get(cycle, []), 2500)
    _assert_within_limits(positions)
    assert positions[-1, 3] == pytest.approx(UPPER[3], abs=1e-9)


def test_a_command_after_a_long_gap_is_no_speed() -> None:
    late = Q0 + 0.02
    # after a second of nothing, 20 mrad more is 0.02 rad/s, not 1 rad/s extrapolated
    positions = _run(lambda cycle: [late] if cycle == 1000 else [], 1500)
    _assert_within_limits(positions)
    assert np.max(positions - late) < 1e-3
    np.testing.assert_allclose(positions[-1], late, atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 40), st.floats(-1.0, 1.0), st.integers(0, 13)), min_size=1, max_size=40))
def test_any_command_stream_stays_within_the_limits(stream: list[tuple[int, float, int]]) -> None:
    """Random arrival gaps (0 = together with the previous), steps and joints, clamped into
    the joint limits like the simulator does: the reference never leaves the limits and
    Ruckig never fails."""
    schedule: dict[int, list[np.ndarray]] = {}
    cycle, q = 0, Q0.copy()
    for gap, delta, joint in stream:
        cycle += gap
        q = np.clip(q + np.eye(14)[joint] * delta, LOWER, UPPER)
        schedule.setdefault(cycle, []).append(q)
    _assert_within_limits(_run(lambda c: schedule.get(c, []), cycle + 1500))


def test_a_degenerate_input_that_ruckig_cannot_synchronise_is_planned_joint_by_joint() -> None:
    """Captured from a closed-loop run that stopped the sim: at rest on a target that keeps
    a tiny acceleration, Ruckig's synchronisation fails ("error in step 2 ... t sync 0")."""
    from ruckig import InputParameter, OutputParameter, Ruckig, Synchronization

    from shared.sim.joint_generator import _plan

    # the input as logged (only the accelerations' last digits differ)
    acceleration = [2.036378745629008e-05, 5.603118289343456e-05, -7.848900089868495e-05, 5.545938108753035e-06,
                    8.348760562881807e-05, -2.128793141764618e-05, -3.77663388562155e-05, -0.0002637014191009278,
                    8.029734557268853e-05, 0.0003135767901341069, -3.560329631113746e-06, -9.965830400915365e-05,
                    -0.0001119389477111099, -1.274205700951825e-05]
    target_acceleration = list(acceleration)
    target_acceleration[2], target_acceleration[7] = -7.848900089868494e-05, -0.0002637014191009257
    frame_velocity = [-7.70235651e-07, -2.119181081e-06, 2.968606912e-06, -2.09827989e-07, -3.15765071e-06,
                      8.05203344e-07, 1.428381309e-06, 1.0856228205e-05, -3.305709962e-06, -1.2909520871e-05,
                      1.46581979e-07, 4.102783841e-06, 4.608347522e-06, 5.24572897e-07]
    inp, out, ruckig = InputParameter(14), OutputParameter(14), Ruckig(14, CYCLE_S)
    inp.current_position = inp.current_velocity = inp.target_position = inp.target_velocity = [0.0] * 14
    inp.current_acceleration, inp.target_acceleration = acceleration, target_acceleration
    inp.max_velocity = (LIMITS["velocity"] - frame_velocity).tolist()
    inp.min_velocity = (-LIMITS["velocity"] - frame_velocity).tolist()
    inp.max_acceleration, inp.max_jerk = LIMITS["acceleration"].tolist(), LIMITS["jerk"].tolist()
    inp.synchronization = Synchronization.Phase
    with pytest.raises(Exception, match="t sync"):  # the failure is Ruckig's own
        Ruckig(14, CYCLE_S).update(inp, OutputParameter(14))
    _plan(ruckig, inp, out, CYCLE_S)
    np.testing.assert_allclose(out.new_acceleration, target_acceleration, atol=1e-9)
    assert inp.synchronization == Synchronization.Phase  # synchronised again from the next plan


def test_a_joint_on_the_edge_of_its_braking_curve_is_planned_after_a_jerk_limited_nudge() -> None:
    """Captured from a closed-loop run that stopped the sim ("error in step 1"): joint 7 of the
    left arm 6 urad from its target, braking at 15.6 rad/s^2 just as fast as its jerk limit
    brings the velocity to zero. Ruckig fails on it, phase-synchronised and alone; nudged
    toward zero acceleration by a share of one cycle's jerk, it plans."""
    from ruckig import InputParameter, OutputParameter, Ruckig, RuckigError, Synchronization

    from shared.sim.joint_generator import _plan

    def logged() -> InputParameter:
        inp = InputParameter(1)
        inp.current_position, inp.current_velocity = [6.337294089053813e-06], [-0.01215787396221998]
        inp.current_acceleration = [15.57879949571065]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [0.0], [0.0], [0.001156409502556244]
        inp.max_velocity, inp.min_velocity = [2.70345292697626], [-2.51654707302374]
        inp.max_acceleration, inp.max_jerk = [20.0], [10000.0]
        return inp

    for synchronization in (Synchronization.Phase, Synchronization.No):
        inp = logged()
        inp.synchronization = synchronization
        with pytest.raises(RuckigError, match="step 1"):  # the failure is Ruckig's own
            Ruckig(1, CYCLE_S).update(inp, OutputParameter(1))
    inp, out = logged(), OutputParameter(1)
    _plan(Ruckig(1, CYCLE_S), inp, out, CYCLE_S)
    jerk = abs(out.new_acceleration[0] - 15.57879949571065) / CYCLE_S
    assert jerk <= 1.1 * 10000.0  # the nudge's share on top of the limit, for this cycle only
    assert abs(out.new_position[0]) < 1e-4 and abs(out.new_velocity[0]) < 0.02


def test_the_same_stream_gives_the_same_reference() -> None:
    commands, _ = _ramp(0.4, until_s=0.3, late=lambda k: k % 3 == 0)
    np.testing.assert_array_equal(_run(commands, 500), _run(commands, 500))


def test_a_malformed_start_is_refused() -> None:
    with pytest.raises(ConfigError, match="7 joints per arm"):
        JointGenerator(np.zeros(13), limits=PANDA, cycle_s=CYCLE_S, command_period_s=PERIOD_S)
