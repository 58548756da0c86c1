"""The arms' 1 kHz joint reference from control-rate commands, as a Franka makes it.

A real Franka is streamed joint positions through a motion generator that keeps every
joint within its velocity, acceleration and jerk limits, and its joint controller tracks
that stream with the stream's velocity as feed-forward. This is the simulated twin: one
jerk-limited online trajectory generator (Ruckig) over all 14 joints, stepped with the
physics, whose output the servos track.

What it aims at. Commands come at the control rate, the generator runs at the physics
rate. Held as a step, each command would make the arm lurch and wait; so the target is
the newest command *extrapolated* along the stream: by its velocity (the difference of
the last two commands over their slots), and by its acceleration when the last three came
one slot apart, with that velocity and acceleration as the target's, for at most
``EXTRAPOLATION_PERIODS`` command periods (and no less than ``EXTRAPOLATION_MIN_S``). A
ramp is then followed without lag and a curved stream within a fraction of a milliradian.
When commands stop the extrapolation stops too: the target becomes the last command at
rest, and the arm comes to rest there within its limits (it never keeps going on a stale
velocity). A late, missing or jumping command only moves the target; the generator turns
any target into a trajectory within the limits, so no input becomes a jump or a burst of
speed.

How it follows a moving target. Ruckig plans to a target *state*; replanning every cycle
to a point that moves on makes it chase the target and arrive only asymptotically (3 mrad
behind after 0.2 s at 0.4 rad/s). So each cycle is planned in the target's frame: the
frame moves with the target velocity, the target is at its origin (with the stream's
acceleration), the joint state is taken relative to it and the velocity limits are
shifted by the target velocity. The plan then ends exactly on the moving target.

One generator for both arms, synchronised, so that the hands keep their grip on a shared
object: all 14 joints reach the target together, and when the gap to the target lies on
one joint-space line (a jump from rest, a stop, falling behind or ahead along the stream)
every joint's limits are scaled to its share of that line, so the correction runs on it
instead of bowing (Ruckig's phase synchronisation alone gives up on that as soon as one
joint cruises at its limit). A plan is carried out as planned until the target's rule
changes (a new command, the extrapolation running out, a joint limit), not replanned
every cycle. Near a joint limit, a joint that could not otherwise stop before it brakes
for it.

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
from shared.vectors import all_true, any_true

EXTRAPOLATION_PERIODS = 2.5
"""How long past the newest command's slot its extrapolation runs. The next is due after
one period; 2.5 bridge one late or missing command (and arrival jitter) without touching
the arm's motion, which halves how far a stream with late commands strays from its path
(1.5 periods: 20.7 mrad worst case, 2.5: 6.7 mrad, 50 Hz commands, a fifth of them late);
two in a row and the arm slows (to ~0.8 of the stream's speed) and catches up."""

EXTRAPOLATION_MIN_S = 0.02
"""The extrapolation runs at least this long, whatever the command rate: how late a command
comes is the scheduler's and the network's doing, in milliseconds at any rate. At 1 kHz 2.5
periods are 2.5 ms, and a cell on two cores delivered its commands in bursts with gaps of 3
to 20 ms (2-11 % of the time the extrapolation had run out and the arm braked toward a
command the stream had already passed, then sped up to catch it). 20 ms leaves 50 and 120 Hz
as they were (2.5 periods are 50 and 20.8 ms there); the real arms' driver carries its stream
for 30 ms at any rate (``shared.franka.limiter.LimiterConfig.extrapolate_s``)."""


def extrapolation_horizon_s(command_period_s: float) -> float:
    """How long past its slot the newest command is carried along the stream at this
    command period: ``EXTRAPOLATION_PERIODS`` periods, at least ``EXTRAPOLATION_MIN_S``."""
    return max(EXTRAPOLATION_PERIODS * command_period_s, EXTRAPOLATION_MIN_S)


ON_TARGET = 1e-9
"""Relative position (rad), velocity (rad/s) and acceleration (rad/s²) below this are
rounding, not motion, and count as zero: Ruckig can fail to synchronise on 1e-14 offsets,
and zeroing them moves the reference by at most a nanoradian."""

MOVING_RAD = 1e-6
"""A joint with less than this to go (or this share of the largest) is not held to the
others' straight line."""

STREAM_ACCELERATION_SHARE = 0.5
"""The stream's acceleration is extrapolated only while no joint's exceeds this share of its
limit: beyond, three commands disagree too much to be one smooth motion."""

COLLINEAR = 0.02
"""Relative position, velocity and acceleration count as one line when the second singular
value of the three is below this share of the first."""

STREAM_VELOCITY_SHARE = 0.9
"""A stream is extrapolated only while it asks at most this share of each joint's velocity
limit, so the generator always has speed in hand to close a gap (on a late command); a
faster one is a jump, and its commands are targets at rest."""
_NUDGE_SHARES = (0.0, 1e-4, 1e-2, 1e-1)
"""Shares of one cycle's jerk-limited acceleration change by which ``_plan`` moves a state
Ruckig cannot plan from toward zero acceleration, tried in turn (0: the state as it is)."""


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
        self._horizon_s = extrapolation_horizon_s(command_period_s)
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
        self._stream_acceleration = np.zeros_like(q0)
        self._target_acceleration = np.zeros_like(q0)  # of the latest target
        # Whether those (and ``_braking``) have a non-zero entry, kept beside them: the cycle
        # asks every millisecond, and a numpy reduction over 14 joints costs 2-4 us each
        # (several per cycle, next to a 100 us physics step); they change only with a command
        # or a limit.
        self._stream_moving = self._stream_accelerating = self._target_accelerating = False
        self._any_braking = False
        # the last (up to) three commands: (q, slot in the stream, arrival time)
        self._history: list[tuple[np.ndarray, int, float]] = [(q0.copy(), 0, -np.inf)]
        self._slot_zero_s = 0.0
        self._commands = 0  # commands so far: with the target's rule, the key of its frame
        self._frame: tuple[object, ...] = ()
        self._braking = np.zeros(q0.size, dtype=bool)  # joints stopping for a limit
        self._braking_at = np.zeros_like(q0)
        self._at_rest = np.zeros_like(q0)
        self._no_joints = (False,) * q0.size  # no joint at a limit or braking, as the frame key says it
        self._stream_velocity_cap = STREAM_VELOCITY_SHARE * self._max_velocity
        # the farthest any joint may travel before it can stop, at full speed and acceleration
        stop_room = np.array([_stopping_distance(v, a, a, j) for v, a, j in zip(
            self._max_velocity.tolist(), self._max_acceleration.tolist(), self._max_jerk.tolist())]
        ) + self._max_velocity * cycle_s
        self._middle = 0.5 * (self._lower + self._upper)
        self._free_half_range = 0.5 * (self._upper - self._lower) - stop_room
        # per joint as plain floats, for the limit guard: (lower, upper, max acceleration, max jerk)
        self._joint_limits = list(zip(self._lower.tolist(), self._upper.tolist(),
                                      self._max_acceleration.tolist(), self._max_jerk.tolist()))

    @property
    def time_s(self) -> float:
        """Cycles run so far times the cycle: the time of the latest sample."""
        return self._cycles * self._cycle_s

    @property
    def sample(self) -> JointSample:
        """The latest reference (the start posture at rest before the first update)."""
        return self._sample

    def command(self, q: np.ndarray) -> None:
        """A new joint command, now.

        Each command stands for its slot in the stream (one per command period), not for
        the cycle it landed on: at 120 Hz over 1 kHz cycles they land 8 or 9 ms apart,
        and taking that literally would wobble the target. A command that lands with the
        previous one shows that the previous one was late (rather than one after a
        missing command), so both get consecutive slots. The stream's velocity is the
        difference of the last two commands over their slots, its acceleration the
        change of that over the last three when they came one slot apart. A command
        further away than the joints may go in its time is a jump, not a stream: its
        target is the command itself at rest, reached on a straight joint line as fast
        as the limits allow."""
        q, now_s, period_s = np.array(q, dtype=float), self.time_s, self._period_s
        last_q, last_slot, last_arrived_s = self._history[-1]
        if now_s - last_arrived_s < 0.5 * period_s and len(self._history) > 1:
            self._history[-1] = (last_q, self._history[-2][1] + 1, last_arrived_s)
            slot = self._history[-1][1] + 1
        else:
            slot = last_slot + max(1, round((now_s - self._slot_s(last_slot)) / period_s))
        if abs(self._slot_s(slot) - now_s) > 0.5 * period_s:  # the stream's clock is off: restart it here
            self._slot_zero_s = now_s - slot * period_s
        self._history = [*self._history[-2:], (q, slot, now_s)]
        rates = [(b[0] - a[0]) / ((b[1] - a[1]) * period_s) for a, b in zip(self._history, self._history[1:])]
        velocity = rates[-1]
        if all_true(np.abs(velocity) <= self._stream_velocity_cap):
            self._stream_velocity = velocity
            acceleration = (rates[-1] - rates[0]) / period_s
            steady = len(rates) == 2 and slot - self._history[0][1] == 2 and all_true(
                np.abs(acceleration) <= STREAM_ACCELERATION_SHARE * self._max_acceleration)
            self._stream_acceleration = acceleration if steady else self._at_rest
        else:
            self._stream_velocity = self._stream_acceleration = self._at_rest
        self._stream_moving = bool(np.count_nonzero(self._stream_velocity))
        self._stream_accelerating = bool(np.count_nonzero(self._stream_acceleration))
        self._command, self._command_s = q, self._slot_s(slot)
        self._commands += 1
        self._braking[:] = False
        self._any_braking = False

    def _slot_s(self, slot: int) -> float:
        return self._slot_zero_s + slot * self._period_s

    def update(self) -> JointSample:
        """Advance one cycle toward the target; the new sample is the reference for the
        end of the cycle. Raises ``SolverError`` if Ruckig finds no trajectory even
        unsynchronised (each joint alone always has one within its limits)."""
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
            # (a target that accelerates along the stream is followed closely: no line to keep)
            line = None if self._target_accelerating else _common_direction(
                offset, relative_velocity * self._period_s, relative_acceleration * self._period_s**2)
            if line is not None:
                straight = _straight_line_limits(line, limits)
                # only if the joints start within them: Ruckig cannot plan from beyond a limit
                if (all_true(np.abs(relative_velocity) <= straight[0])
                        and all_true(np.abs(relative_acceleration) <= straight[2])):
                    limits = straight
            # (lists: Ruckig's binding converts them ~15x faster than numpy arrays)
            inp.current_position, inp.current_velocity, inp.current_acceleration = (
                offset.tolist(), relative_velocity.tolist(), relative_acceleration.tolist())
            inp.max_velocity, inp.min_velocity = limits[0].tolist(), (-limits[1]).tolist()
            inp.max_acceleration, inp.max_jerk = limits[2].tolist(), limits[3].tolist()
            inp.target_acceleration = self._target_acceleration.tolist()
            self._frame = frame
        _plan(self._ruckig, inp, self._output, self._cycle_s)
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
        """Target position and velocity at ``time_s`` (its acceleration goes to
        ``_target_acceleration``): the newest command extrapolated while it is fresh, else
        the command itself at rest; held within the joint limits, and braking for a limit
        the arm could not otherwise stop at. With them the key of the frame they move in:
        it changes only when the target's rule does (every cycle while it accelerates)."""
        age_s = time_s - self._command_s
        fresh = age_s <= self._horizon_s and self._stream_moving  # else: at rest anyway
        rule: object = fresh
        self._target_acceleration, self._target_accelerating = self._at_rest, False
        if fresh and self._stream_accelerating:
            a = self._stream_acceleration
            velocity = self._stream_velocity + a * age_s
            if np.count_nonzero(np.abs(velocity) > self._stream_velocity_cap):
                # it would speed past the limit: on at the stream's velocity
                position, velocity = self._command + self._stream_velocity * age_s, self._stream_velocity
            else:
                position = self._command + self._stream_velocity * age_s + 0.5 * a * age_s**2
                self._target_acceleration, self._target_accelerating = a, True
                rule = self._cycles  # the target accelerates: a new frame every cycle
        elif fresh:
            position, velocity = self._command + self._stream_velocity * age_s, self._stream_velocity
        else:
            position, velocity = self._command, self._at_rest
        clear = self._clear_of_limits(position) & self._clear_of_limits(self._sample.position_rad)
        if not self._any_braking and all_true(clear):
            return (self._commands, rule, self._no_joints, self._no_joints), position, velocity  # the usual case
        return self._guarded_at_limits(rule, position, velocity, guarded=(~clear | self._braking).tolist())

    def _guarded_at_limits(self, rule: object, position: np.ndarray, velocity: np.ndarray,
                           guarded: list[bool]) -> tuple[tuple[object, ...], np.ndarray, np.ndarray]:
        """The target held within the joint limits, and braking for a limit the arm could not
        otherwise stop at: a joint heading for a limit it could not stop at by next cycle
        brakes for it from now until the next command (Ruckig does not plan around position
        limits, and a stream clamped at a limit would stop dead there).

        Per joint on plain floats: it runs every cycle while any joint is within its
        full-speed stopping distance of a limit (a held object's posture can keep one there),
        where some 35 numpy calls on 14-vectors cost about as much as the physics step. The
        same operations as on the arrays, so the same numbers. Only the ``guarded`` joints
        (near a limit, or braking) are gone through: for the others every step below leaves
        the target as it is (``_clear_of_limits``), and skipping them halves the guard's cost
        while a held posture keeps one or two joints near a limit."""
        current = self._sample
        positions, velocities = position.tolist(), velocity.tolist()
        accelerations = self._target_acceleration.tolist()
        braking, braking_at = self._braking.tolist(), self._braking_at.tolist()
        at_limit = [False] * len(positions)
        q_now, qd_now, qdd_now = (current.position_rad.tolist(), current.velocity_rad_s.tolist(),
                                  current.acceleration_rad_s2.tolist())
        for j in [joint for joint, guard in enumerate(guarded) if guard]:
            lower, upper, max_acceleration, max_jerk = self._joint_limits[j]
            q, qd, qdd = q_now[j], qd_now[j], qdd_now[j]
            p = positions[j]
            p = p if p > lower else lower  # np.clip's order and ties
            p = p if p < upper else upper
            at_limit[j] = p == upper or p == lower
            upward = qd > 0
            limit = upper if upward else lower
            speed = abs(qd)
            stopping = _stopping_distance(speed, (1.0 if upward else -1.0) * qdd, max_acceleration, max_jerk)
            if not braking[j] and stopping + speed * self._cycle_s >= abs(limit - q):
                braking[j], braking_at[j] = True, limit
            positions[j] = braking_at[j] if braking[j] else p
            if braking[j] or at_limit[j]:
                velocities[j] = accelerations[j] = 0.0
        self._braking, self._braking_at = np.array(braking), np.array(braking_at)
        self._any_braking = any(braking)
        self._target_acceleration = np.array(accelerations)
        self._target_accelerating = any(accelerations)
        frame = (self._commands, rule, tuple(at_limit), tuple(braking))
        return frame, np.array(positions), np.array(velocities)

    def _clear_of_limits(self, position: np.ndarray) -> np.ndarray:
        """Per joint: further from both its limits than it could need to stop, from any speed
        and acceleration within its limits, so neither clamping nor braking can touch it."""
        return np.abs(position - self._middle) < self._free_half_range


def _plan(ruckig: Ruckig, inp: InputParameter, out: OutputParameter, cycle_s: float) -> None:
    """One Ruckig cycle, synchronised, or each joint on its own where synchronising fails.

    Ruckig's synchronisation can fail on degenerate inputs that are all but on target,
    e.g. at rest relative to a target that keeps a small acceleration (seen in the closed
    loop: "error in step 2 ... t sync 0"); unsynchronised, every joint alone is solvable
    in exact arithmetic. In floating point even that can fail when a joint's state lies
    on the very edge of its braking curve (seen: 6 urad from the target at 15.6 rad/s^2,
    "error in step 1"). Then the current acceleration is moved toward zero by a growing
    share of what the jerk limit allows in one cycle (``_NUDGE_SHARES``) and Ruckig is
    asked again: in that cycle the jerk may exceed its limit by that share, at most 10 %.
    """
    failure: object = None
    for share in _NUDGE_SHARES:
        if share:
            step = share * np.asarray(inp.max_jerk) * cycle_s
            acceleration = np.asarray(inp.current_acceleration)
            inp.current_acceleration = (acceleration - np.clip(acceleration, -step, step)).tolist()
        for synchronization in (Synchronization.Phase, Synchronization.No):
            inp.synchronization = synchronization
            try:
                result = ruckig.update(inp, out)
            except (RuckigError, ValueError) as error:  # ValueError: a result code the binding does not name
                result, failure = None, error
            if result in (Result.Working, Result.Finished):
                inp.synchronization = Synchronization.Phase
                return
            failure = failure if result is None else result
    inp.synchronization = Synchronization.Phase
    raise SolverError(f"joint generator: Ruckig found no trajectory: {failure}")


def _stopping_distance(speed: float, acceleration: float, max_acceleration: float, max_jerk: float) -> float:
    """An upper bound on how far a joint at ``speed`` with ``acceleration`` (both along its
    motion) travels before it can be at rest: first the acceleration is ramped to zero
    (gaining a^2 / 2j), then a jerk-limited stop from v covers v^2 / 2a + v a / 2j."""
    rising = acceleration if acceleration > 0.0 else 0.0
    ramp_s = rising / max_jerk
    speed_then = speed + rising * ramp_s / 2
    ramp_m = speed * ramp_s + rising * (ramp_s * ramp_s) / 2  # squares as numpy's (x * x, not pow)
    return ramp_m + (speed_then * speed_then) / (2 * max_acceleration) + speed_then * max_acceleration / (2 * max_jerk)


def _common_direction(*vectors: np.ndarray) -> np.ndarray | None:
    """The joint-space line that the relative position, velocity and acceleration (each
    scaled to comparable units) all lie on, or None if they do not: the generator is at
    rest off the target (a jump), or behind or ahead of it along the stream's own
    direction (a late command, a stop)."""
    stacked = np.column_stack(vectors)
    if not any_true(np.abs(stacked) > MOVING_RAD):
        return None
    left, singular, _ = np.linalg.svd(stacked, full_matrices=False)
    if singular[1] > COLLINEAR * singular[0]:
        return None
    return left[:, 0]


def _straight_line_limits(line: np.ndarray, limits: list[np.ndarray]) -> list[np.ndarray]:
    """Limits that keep a correction along ``line`` on that line in joint space.

    ``limits`` are the upward and downward speed, acceleration and jerk per joint. Ruckig's
    phase synchronisation keeps a straight line only when every joint's share of the move
    fits its own limits, and falls back to time synchronisation (same start and end, but
    bowed, which moves one hand against the other) otherwise, e.g. when the slowest joint
    cruises at its velocity limit. Scaling every joint's limits to its share of the line
    under the tightest joint's makes the profiles proportional. Joints that (nearly) do
    not take part keep their own limits.
    """
    share = np.abs(line)
    moving = share > MOVING_RAD * float(np.max(share))
    straight = []
    for limit in (np.minimum(limits[0], limits[1]), limits[2], limits[3]):
        per_unit = float(np.min(limit[moving] / share[moving]))
        straight.append(np.where(moving, per_unit * share, limit))
    return [straight[0], straight[0], straight[1], straight[2]]


def _rounding_as_zero(values: np.ndarray) -> np.ndarray:
    return np.where(np.abs(values) < ON_TARGET, 0.0, values)
