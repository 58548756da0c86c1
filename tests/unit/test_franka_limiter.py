"""The driver's safe joint stream, without a robot: limits, watchdog, resume, reconnect."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.errors import ConfigError
from shared.franka import ArmLimiter, LimiterConfig
from shared.robot.franka_limits import FR3, PANDA

DT = 1.0 / 120.0
Q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.8, 0.5])


def _run(limiter: ArmLimiter, commands, *, start_s: float = 0.0, seconds: float, bus_period_s: float = 0.02,
         measured=None):
    """Step at 120 Hz for ``seconds``, offering commands(t) every bus period; yields setpoints."""
    t, next_bus = start_s, start_s
    out = []
    while t < start_s + seconds - 1e-9:
        if commands is not None and t >= next_bus - 1e-9:
            limiter.command(commands(t), t)
            next_bus += bus_period_s
        setpoint = limiter.step(t, measured if measured is not None else limiter_reference(limiter))
        out.append((t, setpoint))
        t += DT
    return out


def limiter_reference(limiter: ArmLimiter) -> np.ndarray:
    """An arm that tracks its reference exactly (the correction term is then zero)."""
    return limiter._q.copy()  # noqa: SLF001 (the test's ideal arm)


def _bounds(limits, config):
    return limits.array("velocity_rad_s") * config.velocity_scale, limits.array("acceleration_rad_s2") * config.acceleration_scale


def test_a_moving_command_stream_is_followed_closely():
    config = LimiterConfig()
    limiter = ArmLimiter(FR3, config)
    limiter.reset(Q0, 0.0)
    amplitude = np.array([0.3, 0.0, 0.0, 0.2, 0.0, 0.0, 0.3])
    wave = lambda t: Q0 + amplitude * np.sin(2 * np.pi * 0.5 * t)  # noqa: E731
    out = _run(limiter, wave, seconds=4.0)
    errors = [np.max(np.abs(sp.q_ref - wave(t))) for t, sp in out if t > 1.0]
    assert max(errors) < 0.02  # rad, with the stream at 50 Hz and the reference at 120 Hz
    assert all(sp.following and not sp.stopped for t, sp in out if t > 0.05)
    assert limiter.counts[0].clipped_velocity == limiter.counts[0].clipped_acceleration == 0


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.floats(-6.0, 6.0), min_size=7, max_size=7), min_size=1, max_size=12),
       st.sampled_from([PANDA, FR3]))
def test_no_command_makes_the_reference_jump_or_leave_the_limits(targets, limits):
    """Whatever arrives (jumps of any size, out-of-range joints), the reference keeps
    every joint within range, below the velocity bound and within the acceleration bound."""
    config = LimiterConfig()
    limiter = ArmLimiter(limits, config)
    limiter.reset(np.clip(Q0, limits.lower_rad, limits.upper_rad), 0.0)
    v_max, a_max = _bounds(limits, config)
    targets = [np.array(t) for t in targets]
    out = _run(limiter, lambda t: targets[min(int(t / 0.25), len(targets) - 1)], seconds=3.0)
    previous = np.zeros(7)
    for _, sp in out:
        assert np.all(sp.q_ref >= limits.array("lower_rad") - 1e-9) and np.all(sp.q_ref <= limits.array("upper_rad") + 1e-9)
        assert np.all(np.abs(sp.v_ref) <= v_max + 1e-9)
        assert np.all(np.abs(sp.v_ref - previous) <= a_max * DT + 1e-9)
        assert np.all(np.abs(sp.velocity) <= limits.array("velocity_rad_s") + 1e-9)
        previous = sp.v_ref


def test_out_of_range_and_fast_commands_are_clipped_and_counted():
    limiter = ArmLimiter(FR3, LimiterConfig())
    limiter.reset(Q0, 0.0)
    beyond = Q0.copy()
    beyond[3] = 0.5  # joint 4 must stay below -0.1518 on an FR3
    limiter.command(beyond, 0.0)
    assert limiter.counts[0].clipped_position == 1
    for i in range(240):
        setpoint = limiter.step(i * DT, limiter_reference(limiter))
    assert setpoint.q_ref[3] <= FR3.upper_rad[3] + 1e-9
    limiter.step(2.0, limiter_reference(limiter))
    limiter.command(Q0, 2.0)
    limiter.command(Q0 + 1.0, 2.02)  # a 1 rad step in one bus period: 50 rad/s asked for
    assert limiter.counts[0].clipped_velocity == 1
    setpoint = limiter.step(2.02 + DT, limiter_reference(limiter))
    assert np.all(np.abs(setpoint.v_ref) <= FR3.array("acceleration_rad_s2") * 0.5 * (0.02 + DT) + 1e-9)


def test_a_silent_stream_brings_the_arm_to_a_smooth_stop_and_the_return_resumes_without_a_jump():
    config = LimiterConfig()
    limiter = ArmLimiter(FR3, config)
    limiter.reset(Q0, 0.0)
    v_max, a_max = _bounds(FR3, config)
    ramp = lambda t: Q0 + 0.4 * t  # noqa: E731  (0.4 rad/s on every joint)
    moving = _run(limiter, ramp, seconds=1.0)
    assert moving[-1][1].following and np.all(np.abs(moving[-1][1].v_ref) > 0.3)
    silent = _run(limiter, None, start_s=1.0, seconds=1.0)
    stops = [sp for _, sp in silent if sp.stopped]
    assert stops, "the watchdog never stopped the arm"
    assert limiter.counts[0].watchdog_stops == 1
    held = stops[-1].q_ref
    # the stop began after watchdog_s and took at most v/a more; then the arm holds still
    first_stop_s = next(t for t, sp in silent if sp.stopped)
    assert first_stop_s <= 1.0 + config.watchdog_s + 0.4 / a_max.min() + 2 * DT
    assert all(np.allclose(sp.q_ref, held) for _, sp in silent if sp.stopped)
    # the stream returns from elsewhere: the reference starts at rest where it held
    previous = silent[-1][1]
    resumed = _run(limiter, lambda t: held + 0.3, start_s=2.0, seconds=1.0)
    for _, sp in resumed:
        assert np.all(np.abs(sp.v_ref - previous.v_ref) <= a_max * DT + 1e-9)
        assert np.all(np.abs(sp.q_ref - previous.q_ref) <= v_max * DT + 1e-9)
        previous = sp
    assert resumed[-1][1].following and np.allclose(resumed[-1][1].q_ref, held + 0.3, atol=0.01)


def test_reset_forgets_every_command_from_before_the_reconnect():
    limiter = ArmLimiter(FR3, LimiterConfig())
    limiter.reset(Q0, 0.0)
    limiter.command(Q0 + 0.5, 0.5)
    limiter.reset(Q0 - 0.2, 1.0)  # reconnected: the arm is somewhere else now
    assert not limiter.command(Q0 + 0.5, 0.9)  # sent before the reconnect: refused
    assert limiter.counts[0].stale_dropped == 1
    setpoint = limiter.step(1.0 + DT, Q0 - 0.2)
    assert np.allclose(setpoint.q_ref, Q0 - 0.2) and np.allclose(setpoint.velocity, 0.0)
    assert setpoint.stopped and not setpoint.following


def test_the_streamed_velocity_corrects_toward_the_reference_within_the_velocity_limit():
    limiter = ArmLimiter(FR3, LimiterConfig(gain_per_s=20.0))
    limiter.reset(Q0, 0.0)
    lagging = Q0 - 0.01
    setpoint = limiter.step(DT, lagging)
    assert np.allclose(setpoint.velocity, 20.0 * 0.01)
    far = Q0 - 1.0
    setpoint = limiter.step(2 * DT, far)
    assert np.allclose(np.abs(setpoint.velocity), FR3.array("velocity_rad_s"))
    assert limiter.counts[0].clipped_stream == 1


def test_bad_input_is_refused_and_counted_never_raised():
    limiter = ArmLimiter(PANDA, LimiterConfig())
    limiter.reset(Q0, 0.0)
    for bad in ([np.nan] * 7, [0.0] * 6, "seven", None):
        assert not limiter.command(bad, 0.1)
    assert limiter.counts[0].rejected == 4
    setpoint = limiter.step(DT, [np.inf] * 7)  # unreadable measurement: no correction, no crash
    assert np.allclose(setpoint.velocity, 0.0)


def test_config_and_seeding_errors_are_clear():
    with pytest.raises(ConfigError, match="velocity_scale"):
        LimiterConfig(velocity_scale=1.5)
    with pytest.raises(ConfigError, match="before reset"):
        ArmLimiter(FR3).step(0.0, Q0)
    with pytest.raises(ConfigError, match="finite"):
        ArmLimiter(FR3).reset([np.nan] * 7, 0.0)


def test_a_slow_down_acts_on_every_joint_of_both_arms_alike():
    """Only the left shoulder's command is too fast; the whole reference slows by one factor,
    so every joint of both arms has covered the same fraction of its move at every cycle
    (the path in joint space, and the hands' distance on it, is kept; only time stretches)."""
    config = LimiterConfig()
    limiter = ArmLimiter(FR3, config, arms=2)
    start = np.concatenate([Q0, Q0])
    for arm in (0, 1):
        limiter.reset(start[7 * arm: 7 * arm + 7], 0.0, arm=arm)
    move = np.zeros(14)
    move[0] = 1.0  # left j1: 1 rad in 0.4 s, 2.5 rad/s against a 1.31 rad/s bound
    move[[3, 8, 12]] = [0.1, -0.05, 0.08]  # slow joints elsewhere, the right arm's too
    ramp = lambda t: start + move * min(t / 0.4, 1.0)  # noqa: E731
    t = 0.0
    fractions = []
    while t < 1.5:
        limiter.command(ramp(t), t)
        q_ref = np.concatenate([limiter.step(t, limiter._q[7 * a: 7 * a + 7], arm=a).q_ref for a in (0, 1)])  # noqa: SLF001
        moving = move != 0
        fractions.append((q_ref - start)[moving] / move[moving])
        t += DT
    fractions = np.array(fractions)
    assert np.max(np.ptp(fractions, axis=1)) < 1e-6  # one fraction for all joints at every cycle
    assert fractions[48, 0] < 0.9 and fractions[-1, 0] == pytest.approx(1.0, abs=1e-3)  # slowed, then arrived
    assert limiter.counts[0].clipped_velocity > 0 and limiter.counts[1].clipped_velocity == 0


def test_a_lost_arm_stops_both_and_its_return_resumes_from_its_measured_q():
    limiter = ArmLimiter(FR3, LimiterConfig(), arms=2)
    for arm in (0, 1):
        limiter.reset(Q0, 0.0, arm=arm)
    t = 0.0
    while t < 0.5:
        limiter.command(np.concatenate([Q0, Q0]) + 0.4 * t, t)
        limiter.step(t, limiter._q[:7], arm=0)  # noqa: SLF001
        t += DT
    limiter.lose(1)
    assert not limiter.command(np.concatenate([Q0, Q0]) + 0.4 * t, t)  # nobody follows while an arm is lost
    for _ in range(120):
        setpoint = limiter.step(t, limiter._q[:7], arm=0)  # noqa: SLF001
        t += DT
    assert setpoint.stopped and not setpoint.following and np.allclose(setpoint.v_ref, 0.0)
    with pytest.raises(ConfigError, match="before reset"):
        limiter.step(t, Q0, arm=1)
    limiter.reset(Q0 - 0.1, t, arm=1)  # back, somewhere else
    back = limiter.step(t + DT, Q0 - 0.1, arm=1)
    assert np.allclose(back.q_ref, Q0 - 0.1) and np.allclose(back.velocity, 0.0)
