"""One arm's safe joint stream: the latest command and the time in, a per-cycle setpoint out.

The robot is where harm happens, so the driver trusts nothing the bus sends. Each
cycle this step moves a *reference* (position and velocity per joint) toward the
newest command target, within the model's position, velocity and acceleration limits,
and turns it into the joint velocity franky streams: the reference's velocity plus a
position correction toward it (``gain_per_s``), clipped to the velocity limits again.

- Position: targets outside the joint range are clipped (``clipped_position``); the
  reference also brakes so that it can stop at the range's edge at the acceleration limit.
- Velocity / acceleration: the reference never moves faster than ``velocity_scale``
  x the limit nor changes speed faster than ``acceleration_scale`` x the limit;
  ``clipped_velocity`` / ``clipped_acceleration`` count the commands whose stream asks
  for more (its velocity between consecutive commands, or that velocity's change).
  So nothing the bus sends, a jump of any size included, makes the setpoint jump.
- Watchdog: a command older than ``watchdog_s`` is no longer followed; the reference
  decelerates to rest at the acceleration limit and holds (``stopped``). The next fresh
  command resumes from where the reference is, at rest: no jump.
- Reconnect: ``reset(q_measured, now_s)`` re-seeds the reference at the measured q, at
  rest, and forgets every command received before ``now_s``: a target from before a
  lost connection is never sent after it.

Pure and bus-free: the franky adapter calls ``command`` when a message arrives and
``step`` once per cycle; tests drive it with made-up times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shared.errors import ConfigError
from shared.robot.franka_limits import FrankaLimits
from shared.robot.limits import ARM_DOF as ARM_JOINTS

_TOL = 1e-9


@dataclass(frozen=True)
class LimiterConfig:
    """How hard the driver may drive each arm (fractions of the model's limits) and
    when it stops on a silent stream.

    velocity_scale / acceleration_scale: fractions of the datasheet limits the
        reference may use (a real cell starts well below 1).
    gain_per_s: position correction of the streamed velocity toward the reference
        [1/s]; it removes the arm's tracking error without a lag.
    watchdog_s: a command older than this is not followed any more: smooth stop, hold.
    command_velocity_s: the stream's velocity is measured between commands at least this
        far apart (at a 120 Hz bus rate, bunched arrivals a few ms apart would give spikes).
    extrapolate_s: the newest target is carried forward along the stream's velocity
        for at most this long (about one bus period): between commands the arm keeps
        moving, and a stream that stops cannot carry it further than this.
    """

    velocity_scale: float = 0.5
    acceleration_scale: float = 0.5
    gain_per_s: float = 20.0
    watchdog_s: float = 0.2
    command_velocity_s: float = 0.015
    extrapolate_s: float = 0.03

    def __post_init__(self) -> None:
        for name in ("velocity_scale", "acceleration_scale"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 < value <= 1.0):
                raise ConfigError(f"franka.{name}={value} must be in (0, 1] (a fraction of the model's limit)")
        for name in ("gain_per_s", "watchdog_s", "command_velocity_s", "extrapolate_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ConfigError(f"franka.{name}={value} must be finite and > 0")


@dataclass(frozen=True)
class Setpoint:
    """One cycle's output: the reference (q_ref [rad], v_ref [rad/s]) and the joint
    velocity to stream (velocity [rad/s]); ``stopped`` while the watchdog holds."""

    q_ref: np.ndarray
    v_ref: np.ndarray
    velocity: np.ndarray
    stopped: bool
    following: bool


@dataclass
class LimiterCounts:
    """Cycles (or commands) on which a bound acted, since the limiter was made."""

    commands: int = 0
    rejected: int = 0
    stale_dropped: int = 0
    clipped_position: int = 0
    clipped_velocity: int = 0
    clipped_acceleration: int = 0
    clipped_stream: int = 0
    watchdog_stops: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


@dataclass
class _Command:
    target: np.ndarray
    received_s: float
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(ARM_JOINTS))
    estimated: bool = False  # velocity measured from two commands (not assumed 0 at a start)


class ArmLimiter:
    """The safe stream of one arm; see the module docstring."""

    def __init__(self, limits: FrankaLimits, config: LimiterConfig = LimiterConfig(),
                 counts: LimiterCounts | None = None) -> None:
        self.limits = limits
        self.config = config
        self._lower, self._upper = limits.array("lower_rad"), limits.array("upper_rad")
        self._v_max = limits.array("velocity_rad_s") * config.velocity_scale
        self._a_max = limits.array("acceleration_rad_s2") * config.acceleration_scale
        self._v_stream_max = limits.array("velocity_rad_s")
        self.counts = counts if counts is not None else LimiterCounts()
        self._q: np.ndarray | None = None
        self._v = np.zeros(ARM_JOINTS)
        self._last_s: float | None = None
        self._valid_after_s = -math.inf
        self._command: _Command | None = None
        self._anchor: _Command | None = None  # the command the stream's velocity is measured from
        self._following = False
        self._stopped = True

    @property
    def seeded(self) -> bool:
        """Whether ``reset`` has given the reference a measured starting point."""
        return self._q is not None

    @property
    def stopped(self) -> bool:
        return self._stopped

    def reset(self, q_measured: np.ndarray, now_s: float) -> None:
        """Start from the measured q at rest, ignoring every command received before ``now_s``."""
        q = _finite(q_measured)
        if q is None:
            raise ConfigError(f"ArmLimiter.reset needs {ARM_JOINTS} finite joint angles, got {q_measured!r}")
        self._q = q.copy()
        self._v = np.zeros(ARM_JOINTS)
        self._last_s = now_s
        self._valid_after_s = now_s
        self._command = self._anchor = None
        self._following = False
        self._stopped = True

    def release(self) -> None:
        """Stop following: drop the command, so the reference decelerates to rest and holds."""
        self._command = None

    def command(self, target: object, received_s: float) -> bool:
        """Take a new target (7,) [rad]; False (counted) when it is malformed or older
        than the last reset. Out-of-range joints are clipped here and counted."""
        q = _finite(target)
        if q is None:
            self.counts.rejected += 1
            return False
        if received_s < self._valid_after_s:
            self.counts.stale_dropped += 1
            return False
        self.counts.commands += 1
        clipped = np.clip(q, self._lower, self._upper)
        if np.any(np.abs(clipped - q) > _TOL):
            self.counts.clipped_position += 1
        previous, anchor = self._command, self._anchor
        velocity, estimated, measured = np.zeros(ARM_JOINTS), False, False
        live = previous is not None and anchor is not None and received_s - previous.received_s <= self.config.watchdog_s
        if live:
            # only commands of one live stream tell its velocity, not a gap; and only over
            # at least command_velocity_s (bunched arrivals would give spikes)
            velocity, estimated = previous.velocity, previous.estimated
            dt = received_s - anchor.received_s
            if dt >= self.config.command_velocity_s:
                velocity, measured = (clipped - anchor.target) / dt, True
                if np.any(np.abs(velocity) > self._v_max + _TOL):
                    self.counts.clipped_velocity += 1
                elif previous.estimated and np.any(np.abs(velocity - previous.velocity) > self._a_max * dt + _TOL):
                    self.counts.clipped_acceleration += 1
                estimated = True
        command = _Command(clipped, received_s, np.clip(velocity, -self._v_max, self._v_max), estimated)
        if not live or measured:
            self._anchor = command
        self._command = command
        return True

    def step(self, now_s: float, q_measured: object) -> Setpoint:
        """Advance the reference to ``now_s`` and give this cycle's setpoint.

        Needs ``reset`` first. A malformed measurement streams the reference's own velocity
        (no correction) rather than guessing.
        """
        if self._q is None or self._last_s is None:
            raise ConfigError("ArmLimiter.step before reset: seed it with the measured q")
        dt = max(0.0, now_s - self._last_s)
        self._last_s = now_s
        command = self._command
        fresh = command is not None and now_s - command.received_s <= self.config.watchdog_s
        if self._following and not fresh:
            self.counts.watchdog_stops += 1
        self._following = fresh
        if fresh:
            self._stopped = False
            desired = self._toward(command, now_s)
        else:
            desired = np.zeros(ARM_JOINTS)
        v_new = self._bounded_velocity(desired, dt)
        # the braking bound keeps this clip to rounding
        self._q = np.clip(self._q + v_new * dt, self._lower, self._upper)
        self._v = v_new
        if not fresh and not np.any(self._v):
            self._stopped = True
        measured = _finite(q_measured)
        correction = np.zeros(ARM_JOINTS) if measured is None else self.config.gain_per_s * (self._q - measured)
        stream = self._v + correction
        bounded = np.clip(stream, -self._v_stream_max, self._v_stream_max)
        if np.any(np.abs(bounded - stream) > _TOL):
            self.counts.clipped_stream += 1
        return Setpoint(self._q.copy(), self._v.copy(), bounded, self._stopped, fresh)

    def _toward(self, command: _Command, now_s: float) -> np.ndarray:
        """Velocity that follows the stream: its own velocity, plus closing the gap to the
        target carried forward to now, no faster than a stop at the acceleration bound
        allows (so a step in the command is approached without overshoot)."""
        age_s = min(max(0.0, now_s - command.received_s), self.config.extrapolate_s)
        gap = command.target + command.velocity * age_s - self._q
        closing = np.minimum(self.config.gain_per_s * np.abs(gap), np.sqrt(2.0 * self._a_max * np.abs(gap)))
        return command.velocity + np.sign(gap) * closing

    def _bounded_velocity(self, desired: np.ndarray, dt: float) -> np.ndarray:
        """``desired`` within the velocity bound, the braking bound before each position
        limit and the acceleration bound from the current velocity."""
        v = np.clip(desired, -self._v_max, self._v_max)
        v = np.clip(v, -self._braking_speed(self._q - self._lower, dt), self._braking_speed(self._upper - self._q, dt))
        step = self._a_max * dt
        return np.clip(v, self._v - step, self._v + step)


    def _braking_speed(self, room: np.ndarray, dt: float) -> np.ndarray:
        """The fastest speed toward a limit ``room`` away from which the joint still stops
        before it, decelerating at the bound in steps of ``dt``: v^2 / 2a + 1.5 v dt <= room
        (the stopping distance of the discrete ramp, with a step's margin)."""
        a = self._a_max
        room = np.maximum(room, 0.0)
        return a * (np.sqrt((1.5 * dt) ** 2 + 2.0 * room / a) - 1.5 * dt)


def _finite(value: object) -> np.ndarray | None:
    try:
        array = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return array if array.shape == (ARM_JOINTS,) and np.all(np.isfinite(array)) else None
