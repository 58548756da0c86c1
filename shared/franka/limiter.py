"""The arms' safe joint stream: the latest command and the time in, a per-cycle setpoint out.

The robot is where harm happens, so the driver trusts nothing the bus sends. Each
cycle this step moves a *reference* (position and velocity per joint) toward the
newest command target, within the model's position, velocity and acceleration limits,
and turns it into the joint velocity franky streams: the reference's velocity plus a
position correction toward it (``gain_per_s``), clipped to the velocity limits again.

One reference holds every arm it drives (the cell: both), on one timeline, and each
bound acts on it as *one* scale factor for all joints, never joint by joint: the IK's
command keeps the hands' distance (the grip), and a slow-down that clipped one joint,
or one arm, and not the others would bend the path and squeeze or stretch the object
(per-joint clipping at 120 Hz did: 7-19 mm of grip width error with ideal arms). Scaled
alike, the reference stays on the commanded path, only later.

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
- Reconnect: ``reset(q_measured, now_s, arm=i)`` re-seeds arm i's reference at its
  measured q, at rest, and forgets every command received before ``now_s``: a target
  from before a lost connection is never sent after it. While an arm is lost
  (``lose``) no arm follows the stream: the others come to rest and hold (two hands
  hold one object).

Pure and bus-free: the franky adapter calls ``command`` when a message arrives and
``step`` once per cycle and arm; tests drive it with made-up times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
    velocity: np.ndarray
    estimated: bool = False  # velocity measured from two commands (not assumed 0 at a start)


class ArmLimiter:
    """The safe stream of ``arms`` arms (7 joints each) on one reference; see the module docstring."""

    def __init__(self, limits: FrankaLimits, config: LimiterConfig = LimiterConfig(),
                 counts: list[LimiterCounts] | None = None, *, arms: int = 1) -> None:
        if arms < 1 or (counts is not None and len(counts) != arms):
            raise ConfigError(f"ArmLimiter needs arms >= 1 and one LimiterCounts per arm, got {arms}, {counts!r}")
        self.limits = limits
        self.config = config
        self.arms = arms
        self._n = ARM_JOINTS * arms
        self._lower, self._upper = (np.tile(limits.array(name), arms) for name in ("lower_rad", "upper_rad"))
        self._v_stream_max = np.tile(limits.array("velocity_rad_s"), arms)
        self._v_max = self._v_stream_max * config.velocity_scale
        self._a_max = np.tile(limits.array("acceleration_rad_s2"), arms) * config.acceleration_scale
        self.counts = counts if counts is not None else [LimiterCounts() for _ in range(arms)]
        self._q = np.zeros(self._n)
        self._v = np.zeros(self._n)
        self._seeded = [False] * arms
        self._last_s: float | None = None
        self._valid_after_s = -math.inf
        self._command: _Command | None = None
        self._anchor: _Command | None = None  # the command the stream's velocity is measured from
        self._following = False
        self._stopped = True

    @property
    def seeded(self) -> bool:
        """Whether ``reset`` has given every arm's reference a measured starting point."""
        return all(self._seeded)

    @property
    def stopped(self) -> bool:
        return self._stopped

    def reset(self, q_measured: np.ndarray, now_s: float, *, arm: int = 0,
              limits: FrankaLimits | None = None) -> None:
        """Start arm ``arm`` from its measured q at rest (within ``limits``, the connected
        robot's, if given), ignoring every command received before ``now_s``."""
        q = _finite(q_measured, ARM_JOINTS)
        if q is None:
            raise ConfigError(f"ArmLimiter.reset needs {ARM_JOINTS} finite joint angles, got {q_measured!r}")
        joints = self._joints(arm)
        if limits is not None:
            self._lower[joints], self._upper[joints] = limits.array("lower_rad"), limits.array("upper_rad")
            self._v_stream_max[joints] = limits.array("velocity_rad_s")
            self._v_max[joints] = self._v_stream_max[joints] * self.config.velocity_scale
            self._a_max[joints] = limits.array("acceleration_rad_s2") * self.config.acceleration_scale
        self._q[joints] = q
        self._v[joints] = 0.0
        self._seeded[arm] = True
        self._last_s = now_s if self._last_s is None else max(self._last_s, now_s)
        self._valid_after_s = now_s
        self._command = self._anchor = None
        self._following = False
        self._stopped = not np.any(self._v)

    def lose(self, arm: int) -> None:
        """Arm ``arm``'s connection is gone: nobody follows the stream until it is re-seeded."""
        self._seeded[arm] = False
        self._command = self._anchor = None

    def release(self) -> None:
        """Stop following: drop the command, so the reference decelerates to rest and holds."""
        self._command = None

    def command(self, target: object, received_s: float) -> bool:
        """Take a new target (7 per arm) [rad]; False while an arm is not seeded, and
        (counted) when it is malformed or older than the last reset. Out-of-range joints
        are clipped here and counted."""
        if not self.seeded:
            return False
        q = _finite(target, self._n)
        if q is None:
            self._count("rejected")
            return False
        if received_s < self._valid_after_s:
            self._count("stale_dropped")
            return False
        self._count("commands")
        clipped = np.clip(q, self._lower, self._upper)
        self._count("clipped_position", np.abs(clipped - q) > _TOL)
        previous, anchor = self._command, self._anchor
        velocity, estimated, measured = np.zeros(self._n), False, False
        live = previous is not None and anchor is not None and received_s - previous.received_s <= self.config.watchdog_s
        if live:
            # only commands of one live stream tell its velocity, not a gap; and only over
            # at least command_velocity_s (bunched arrivals would give spikes)
            velocity, estimated = previous.velocity, previous.estimated
            dt = received_s - anchor.received_s
            if dt >= self.config.command_velocity_s:
                velocity, measured = (clipped - anchor.target) / dt, True
                fast = np.abs(velocity) > self._v_max + _TOL
                self._count("clipped_velocity", fast)
                if previous.estimated:
                    jerky = np.abs(velocity - previous.velocity) > self._a_max * dt + _TOL
                    self._count("clipped_acceleration", jerky & ~self._per_arm(fast))
                velocity = velocity * _scale(np.abs(velocity), self._v_max)
                estimated = True
        command = _Command(clipped, received_s, velocity, estimated)
        if not live or measured:
            self._anchor = command
        self._command = command
        return True

    def step(self, now_s: float, q_measured: object, *, arm: int = 0) -> Setpoint:
        """Advance the reference to ``now_s`` (all arms: the first arm to ask in a cycle
        moves it) and give arm ``arm``'s setpoint for its measured q.

        Needs ``reset`` of that arm first. A malformed measurement streams the reference's
        own velocity (no correction) rather than guessing.
        """
        if not self._seeded[arm] or self._last_s is None:
            raise ConfigError("ArmLimiter.step before reset: seed it with the measured q")
        if now_s > self._last_s:
            self._advance(now_s)
        joints = self._joints(arm)
        q_ref, v_ref = self._q[joints].copy(), self._v[joints].copy()
        measured = _finite(q_measured, ARM_JOINTS)
        correction = np.zeros(ARM_JOINTS) if measured is None else self.config.gain_per_s * (q_ref - measured)
        stream = v_ref + correction
        limit = self._v_stream_max[joints]
        bounded = np.clip(stream, -limit, limit)
        if np.any(np.abs(bounded - stream) > _TOL):
            self.counts[arm].clipped_stream += 1
        return Setpoint(q_ref, v_ref, bounded, self._stopped, self._following)

    def _advance(self, now_s: float) -> None:
        dt = now_s - self._last_s
        self._last_s = now_s
        command = self._command
        fresh = self.seeded and command is not None and now_s - command.received_s <= self.config.watchdog_s
        if self._following and not fresh:
            self._count("watchdog_stops")
        self._following = fresh
        if fresh:
            self._stopped = False
            desired = self._toward(command, now_s)
        else:
            desired = np.zeros(self._n)
        v_new = self._bounded_velocity(desired, dt)
        # the braking bound keeps this clip to rounding
        self._q = np.clip(self._q + v_new * dt, self._lower, self._upper)
        self._v = v_new
        if not fresh and not np.any(self._v):
            self._stopped = True

    def _toward(self, command: _Command, now_s: float) -> np.ndarray:
        """Velocity that follows the stream: its own velocity, plus closing the gap to the
        target carried forward to now, no faster than a stop at the acceleration bound
        allows (so a step in the command is approached without overshoot); the joint
        for which that bound is tightest slows all of them alike."""
        age_s = min(max(0.0, now_s - command.received_s), self.config.extrapolate_s)
        gap = command.target + command.velocity * age_s - self._q
        closing = self.config.gain_per_s * gap
        return command.velocity + closing * _scale(np.abs(closing), np.sqrt(2.0 * self._a_max * np.abs(gap)))

    def _bounded_velocity(self, desired: np.ndarray, dt: float) -> np.ndarray:
        """``desired`` scaled (as a whole) within the velocity bound and the braking bound
        before each position limit, then the change from the current velocity scaled
        (as a whole) within the acceleration bound."""
        toward_upper = desired > 0
        room = np.where(toward_upper, self._upper - self._q, self._q - self._lower)
        bound = np.minimum(self._v_max, self._braking_speed(room, dt))
        v = desired * _scale(np.abs(desired), bound)
        change = v - self._v
        return self._v + change * _scale(np.abs(change), self._a_max * dt)

    def _braking_speed(self, room: np.ndarray, dt: float) -> np.ndarray:
        """The fastest speed toward a limit ``room`` away from which the joint still stops
        before it, decelerating at the bound in steps of ``dt``: v^2 / 2a + 1.5 v dt <= room
        (the stopping distance of the discrete ramp, with a step's margin)."""
        a = self._a_max
        room = np.maximum(room, 0.0)
        return a * (np.sqrt((1.5 * dt) ** 2 + 2.0 * room / a) - 1.5 * dt)

    def _joints(self, arm: int) -> slice:
        if not 0 <= arm < self.arms:
            raise ConfigError(f"arm {arm} is not one of this limiter's {self.arms}")
        return slice(ARM_JOINTS * arm, ARM_JOINTS * (arm + 1))

    def _per_arm(self, joints: np.ndarray) -> np.ndarray:
        """A per-joint flag widened to every joint of the arms where it is set."""
        return np.repeat(joints.reshape(self.arms, ARM_JOINTS).any(axis=1), ARM_JOINTS)

    def _count(self, name: str, joints: np.ndarray | None = None) -> None:
        """Count ``name`` for every arm (``joints`` None) or the arms with a flagged joint."""
        hit = [True] * self.arms if joints is None else joints.reshape(self.arms, ARM_JOINTS).any(axis=1)
        for counts, flagged in zip(self.counts, hit):
            if flagged:
                setattr(counts, name, getattr(counts, name) + 1)


def _scale(magnitude: np.ndarray, bound: np.ndarray) -> float:
    """The one factor in [0, 1] that brings every ``magnitude`` within its ``bound``."""
    over = magnitude > bound
    return float(np.min(bound[over] / magnitude[over])) if np.any(over) else 1.0


def _finite(value: object, size: int) -> np.ndarray | None:
    try:
        array = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    return array if array.shape == (size,) and np.all(np.isfinite(array)) else None
