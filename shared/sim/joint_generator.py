"""The arms' 1 kHz joint reference from control-rate commands, as a Franka makes it.

A real Franka is streamed joint positions through a motion generator that keeps every
joint within its velocity, acceleration and jerk limits, and its joint controller tracks
that stream with the stream's velocity as feed-forward. This is the simulated twin: one
jerk-limited online trajectory generator (Ruckig) over all 14 joints, stepped with the
physics, whose output the servos track.

What it aims at. Commands come at the control rate, the generator runs at the physics
rate. Held as a step, each command would make the arm lurch and wait; so the target is
the newest command *extrapolated* by the stream's velocity (the difference of the last
two commands over the periods between them, if no joint asks for more than
``STREAM_VELOCITY_SHARE`` of its limit), with that velocity as the target velocity,
for at most ``EXTRAPOLATION_PERIODS`` command periods. A ramp is then followed without
lag. When commands stop the extrapolation stops too: the target becomes the last command
at rest, and the arm comes to rest there, decelerating within its limits (it never keeps
going on a stale velocity). A late, missing or jumping command only moves the target;
the generator turns any target into a trajectory within the limits, so no input becomes
a jump or a burst of speed.

How it follows a moving target. Ruckig plans to a target *state*; replanning every cycle
to a point that moves on makes it chase the target and arrive only asymptotically (3 mrad
behind after 0.2 s at 0.4 rad/s). So each cycle is planned in the target's frame: the
frame moves with the target velocity, the target is at rest at its origin, the joint
state is taken relative to it and the velocity limits are shifted by the target velocity
(acceleration and jerk are unchanged by a constant-velocity frame). The plan then ends
exactly on the moving target and stays on it.

One generator for both arms, synchronised: all 14 joints reach the target together, and a
move from rest (a jump request, a stream that starts) runs on a straight line in joint
space, so catching up does not move one hand ahead of the other and distort the grip on a
shared object. A plan is carried out as planned until the target's rule changes (a new
command, the extrapolation running out, a joint limit), not replanned every cycle.
Near a joint limit, a joint that could not otherwise stop before it brakes for it.

Deterministic and bus-free: time is the count of cycles since the generator was made, and
``command`` gives each command its slot in the stream on that clock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from ruckig import InputParameter, OutputParameter, Result, Ruckig, RuckigError, Synchronization

from shared.errors import ConfigError, SolverError
from shared.robot.franka_limits import FrankaLimits
from shared.robot.limits import ARM_DOF

EXTRAPOLATION_PERIODS = 1.5
"""How long past the newest command its extrapolation runs: the next command is due after
one period, half a period more absorbs arrival jitter without stopping a moving arm."""

ON_TARGET = 1e-9
"""Relative position (rad), velocity (rad/s) and acceleration (rad/s²) below this are
rounding, not motion, and count as zero: Ruckig can fail to synchronise on 1e-14 offsets,
and zeroing them moves the reference by at most a nanoradian."""

MOVING_RAD = 1e-6
"""A joint with less than this to go is not held to the others' straight line."""

STREAM_VELOCITY_SHARE = 0.9
"""A stream is extrapolated only while it asks at most this share of each joint's velocity
limit, so the generator always has speed in hand to close a gap (on a late command); a
faster one is a jump, and its commands are targets at rest."""


@dataclass(frozen=True)
class JointSample:
    """The generator's output at one cycle: what the servos track."""

    time_s: float
    position_rad: np.ndarray
    velocity_rad_s: np.ndarray
    acceleration_rad_s2: np.ndarray


class JointGenerator:
    """Jerk-limited joint reference for ``len(q0) / 7`` Franka arms, one cycle at a time.

    ``command`` sets the newest joint command (within the joint limits; the caller checks
    and clamps), ``update`` advances one cycle of ``cycle_s`` and returns the reference.
    """

    def __init__(self, q0: np.ndarray, *, limits: FrankaLimits, cycle_s: float, command_period_s: float) -> None:
        q0 = np.array(q0, dtype=float)
        arms, extra = divmod(q0.size, ARM_DOF)
        if q0.shape != (q0.size,) or extra or arms == 0:
            raise ConfigError(f"q0 must hold {ARM_DOF} joints per arm, got shape {q0.shape}")
        if not (cycle_s > 0 and command_period_s > 0):
            raise ConfigError(f"cycle_s={cycle_s} and command_period_s={command_period_s} must be > 0")
        self._lower = np.tile(limits.lower_rad, arms)
        self._upper = np.tile(limits.upper_rad, arms)
        self._max_velocity = np.tile(limits.velocity_rad_s, arms)
        self._cycle_s, self._period_s = cycle_s, command_period_s
        self._horizon_s = EXTRAPOLATION_PERIODS * command_period_s
        self._ruckig = Ruckig(q0.size, cycle_s)
        self._input = InputParameter(q0.size)
        self._max_acceleration = np.tile(limits.acceleration_rad_s2, arms)
        self._max_jerk = np.tile(limits.jerk_rad_s3, arms)
        self._input.target_position = self._input.target_velocity = self._input.target_acceleration = np.zeros_like(q0)
        self._input.synchronization = Synchronization.Phase
        self._output = OutputParameter(q0.size)
        self._cycles = 0
        self._sample = JointSample(0.0, q0.copy(), np.zeros_like(q0), np.zeros_like(q0))
        self._command, self._command_s = q0.copy(), 0.0
        self._stream_velocity = np.zeros_like(q0)
        self._commands = 0  # commands so far: with the target's rule, the key of its frame
        self._frame: tuple[object, ...] = ()
        self._braking = np.zeros(q0.size, dtype=bool)  # joints stopping for a limit
        self._braking_at = np.zeros_like(q0)
        self._at_rest = np.zeros_like(q0)
        self._no_joints = self._braking.tobytes()
        # the farthest any joint may travel before it can stop, at full speed and acceleration
        stop_room = _stopping_distance(self._max_velocity, self._max_acceleration, self._max_acceleration,
                                       self._max_jerk) + self._max_velocity * cycle_s
        self._middle = 0.5 * (self._lower + self._upper)
        self._free_half_range = 0.5 * (self._upper - self._lower) - stop_room

    @property
    def time_s(self) -> float:
        """Cycles run so far times the cycle: the time of the latest sample."""
        return self._cycles * self._cycle_s

    @property
    def sample(self) -> JointSample:
        """The latest reference (the start posture at rest before the first update)."""
        return self._sample

    def command(self, q: np.ndarray) -> None:
        """A new joint command, now. The stream's velocity is its difference from the
        previous command over the command periods between them: commands are made one
        per period, so two that arrive together are still a period apart in motion. A
        command further away than the joints may go in that time is a jump, not a
        stream: its target is the command itself at rest, which the generator reaches
        on a straight joint line as fast as the limits allow."""
        q, now_s = np.array(q, dtype=float), self.time_s
        periods = max(1, round((now_s - self._command_s) / self._period_s))
        velocity = (q - self._command) / (periods * self._period_s)
        within = np.all(np.abs(velocity) <= STREAM_VELOCITY_SHARE * self._max_velocity)
        self._stream_velocity = velocity if within else np.zeros_like(velocity)
        # A command stands for its slot in the stream, not for the cycle it landed on: at
        # 120 Hz over 1 kHz cycles they land 8 or 9 ms apart, and each landing would move
        # the extrapolated target by up to a cycle's travel (a 10 % speed wobble).
        meant_s = self._command_s + periods * self._period_s
        self._command = q
        self._command_s = meant_s if abs(meant_s - now_s) <= 0.5 * self._period_s else now_s
        self._commands += 1
        self._braking[:] = False

    def update(self) -> JointSample:
        """Advance one cycle toward the target; the new sample is the reference for the
        end of the cycle. Raises ``SolverError`` if Ruckig finds no trajectory (it always
        should for inputs kept within the limits, as these are)."""
        time_s = (self._cycles + 1) * self._cycle_s
        frame, position, velocity = self._target(time_s)
        inp = self._input
        if frame != self._frame:
            # A new target frame: its origin is at ``position`` at time_s and moves at
            # ``velocity``; the joint state is taken relative to it. While the frame stays,
            # Ruckig's own output is the next input (pass_to_input), so a plan is carried
            # out as planned (phase-synchronised motion stays on its line) instead of
            # being replanned from rounded states every cycle.
            current = self._sample
            offset = _rounding_as_zero(current.position_rad - (position - velocity * self._cycle_s))
            relative_velocity = _rounding_as_zero(current.velocity_rad_s - velocity)
            relative_acceleration = _rounding_as_zero(current.acceleration_rad_s2)
            limits = [self._max_velocity - velocity, self._max_velocity + velocity,
                      self._max_acceleration, self._max_jerk]
            if not (np.any(relative_velocity) or np.any(relative_acceleration)):
                limits = _straight_line_limits(offset, limits)
            # (lists: Ruckig's binding converts them ~15x faster than numpy arrays)
            inp.current_position, inp.current_velocity, inp.current_acceleration = (
                offset.tolist(), relative_velocity.tolist(), relative_acceleration.tolist())
            inp.max_velocity, inp.min_velocity = limits[0].tolist(), (-limits[1]).tolist()
            inp.max_acceleration, inp.max_jerk = limits[2].tolist(), limits[3].tolist()
            self._frame = frame
        try:
            result = self._ruckig.update(inp, self._output)
        except RuckigError as error:
            raise SolverError(f"joint generator: {error}") from None
        if result not in (Result.Working, Result.Finished):
            raise SolverError(f"joint generator: Ruckig returned {result}")
        out = self._output
        out.pass_to_input(inp)
        self._cycles += 1
        self._sample = JointSample(
            time_s,
            np.array(out.new_position) + position,
            np.array(out.new_velocity) + velocity,
            np.array(out.new_acceleration),
        )
        return self._sample

    def _target(self, time_s: float) -> tuple[tuple[object, ...], np.ndarray, np.ndarray]:
        """Target position and velocity at ``time_s``: the newest command extrapolated
        while it is fresh, else the command itself at rest; held within the joint limits,
        and braking for a limit the arm could not otherwise stop at. With them the key of
        the frame they move in: it changes only when the target's rule does."""
        age_s = time_s - self._command_s
        fresh = age_s <= self._horizon_s and bool(np.any(self._stream_velocity))  # else: at rest anyway
        if fresh:
            position, velocity = self._command + self._stream_velocity * age_s, self._stream_velocity
        else:
            position, velocity = self._command, self._at_rest
        if not self._braking.any() and self._clear_of_limits(position) and self._clear_of_limits(self._sample.position_rad):
            return (self._commands, fresh, self._no_joints, self._no_joints), position, velocity  # the usual case
        position = np.clip(position, self._lower, self._upper)
        at_limit = (position == self._upper) | (position == self._lower)
        # A joint heading for a limit it could not stop at by next cycle brakes for it from
        # now until the next command: Ruckig does not plan around position limits, and a
        # stream clamped at a limit would stop dead there.
        current = self._sample
        upward = current.velocity_rad_s > 0
        limit = np.where(upward, self._upper, self._lower)
        speed = np.abs(current.velocity_rad_s)
        stopping = _stopping_distance(speed, np.where(upward, 1.0, -1.0) * current.acceleration_rad_s2,
                                      self._max_acceleration, self._max_jerk)
        newly = ~self._braking & (stopping + speed * self._cycle_s >= np.abs(limit - current.position_rad))
        self._braking_at = np.where(newly, limit, self._braking_at)
        self._braking |= newly
        position = np.where(self._braking, self._braking_at, position)
        velocity = np.where(self._braking | at_limit, 0.0, velocity)
        frame = (self._commands, fresh, at_limit.tobytes(), self._braking.tobytes())
        return frame, position, velocity

    def _clear_of_limits(self, position: np.ndarray) -> bool:
        """Every joint further from both its limits than it could need to stop."""
        return bool((np.abs(position - self._middle) < self._free_half_range).all())


def _stopping_distance(speed: np.ndarray, acceleration: np.ndarray, max_acceleration: np.ndarray,
                       max_jerk: np.ndarray) -> np.ndarray:
    """An upper bound on how far a joint at ``speed`` with ``acceleration`` (both along its
    motion) travels before it can be at rest: first the acceleration is ramped to zero
    (gaining a^2 / 2j), then a jerk-limited stop from v covers v^2 / 2a + v a / 2j."""
    rising = np.maximum(acceleration, 0.0)
    ramp_s = rising / max_jerk
    speed_then = speed + rising * ramp_s / 2
    ramp_m = speed * ramp_s + rising * ramp_s**2 / 2
    return ramp_m + speed_then**2 / (2 * max_acceleration) + speed_then * max_acceleration / (2 * max_jerk)


def _straight_line_limits(offset: np.ndarray, limits: list[np.ndarray]) -> list[np.ndarray]:
    """Limits that make a move from rest to the origin a straight joint line.

    ``limits`` are the upward and downward speed, acceleration and jerk per joint. Ruckig's
    phase synchronisation keeps a straight line only when every joint's share of the move
    fits its own limits, and falls back to time synchronisation (same start and end, but
    bowed) otherwise, e.g. when the slowest joint cruises at its velocity limit. Scaling
    every joint's limits to its share of the move under the tightest joint's makes the
    profiles proportional. Joints that (nearly) do not move keep their limits.
    """
    distance = np.abs(offset)
    moving = distance > MOVING_RAD
    if not np.any(moving):
        return limits
    downward = offset > 0  # toward the origin
    speed = np.where(downward, limits[1], limits[0])
    straight = []
    for limit in (speed, limits[2], limits[3]):
        per_rad = float(np.min(limit[moving] / distance[moving]))
        straight.append(np.where(moving, per_rad * distance, limit))
    return [straight[0], straight[0], straight[1], straight[2]]


def _rounding_as_zero(values: np.ndarray) -> np.ndarray:
    return np.where(np.abs(values) < ON_TARGET, 0.0, values)
