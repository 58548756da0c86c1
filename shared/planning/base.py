"""The interface both planners implement, and the integration they share.

Both planners are bus-free and deterministic and share one small interface, so the
service, the evaluation and the tests drive them identically. They assume one call per
sample at ``rate_hz`` (``time_s`` is carried through, not used for dt).

Each prediction integrates from the planner's *own* previous prediction (as the offline
rollout does), not from the measured hands: a position-servoed arm lags its command by
about speed x servo time constant, so re-integrating ``measured + v*dt`` every step would
move the robot at only a fraction of the planned speed (~dt / 0.1 s = 1/5 at 50 Hz on
the simulated Panda). The plan a prediction starts from is kept within ``max_lead_m`` of the
measured hands, so a blocked robot re-anchors the plan instead of leaving it behind
(``shared.planning.limits.DEFAULT_MAX_LEAD_M`` says why 5 cm: the bound must not cap the
plan's speed at lead / lag).

Missing data (NaN or None) never raises: a non-finite receiver hand is replaced by its
last finite value (before any, the planner holds the robot still and reports the prior
phase); a non-finite robot hand by the planner's own last prediction; a missing object
by the midpoint of the robot's hands (the robot holds it until the receiver takes it).

``PlanLimits`` (``shared.planning.limits``) bounds what either velocity law asks for, as a
giver's arm would: an acceleration limit (a controller that jumps to full speed makes
servos overshoot) and, while the robot holds the object and the input says where contact
happens, an approach limit: the object closes on the receiver's nearer hand no faster than
the remaining gap over ``approach_time_s``, so the robot slows into the hand instead of
pushing the object into a palm that has already stopped (which strains the grip). Given
the grip stage's workspace boxes, the hands also brake before their walls rather than
being stopped at one.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.planning.limits import PlanLimits
from shared.vectors import vector_norm


def _vec3(value: object, name: str, allow_none: bool = False) -> NDArray[np.float64] | None:
    if value is None and allow_none:
        return None
    arr = np.asarray(value, dtype=float)
    if arr.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), got {arr.shape}")
    return arr


@dataclass(frozen=True)
class PlannerInput:
    """One observation, metres in the robot world frame. NaN marks a missing value."""

    time_s: float
    receiver_left: NDArray[np.float64]
    receiver_right: NDArray[np.float64]
    robot_left: NDArray[np.float64]
    robot_right: NDArray[np.float64]
    object: NDArray[np.float64] | None = None
    robot_holds: bool = True
    """False once the robot's grippers have let go of the object (the handover is over for
    the robot); planners that cannot see release from the hands alone use it."""
    contact_x_m: float | None = None
    """How far along x (toward the receiver) a receiver hand's tracked point is from the
    object's centre when the hand touches it: half the object's depth plus the hand's own
    half-length. None (unknown) turns the approach limit off."""
    receiver_height_m: float | None = None
    """The receiver's stature [m] when the mocap source knows it; None: unknown."""
    giver_height_m: float | None = None
    """The giver's stature [m], where the giver is a person (an offline rollout in a person's
    place); None: the robot's, the stature it stands in for (the model's training givers')."""

    def __post_init__(self) -> None:
        for name in ("receiver_left", "receiver_right", "robot_left", "robot_right"):
            object.__setattr__(self, name, _vec3(getattr(self, name), name))
        object.__setattr__(self, "object", _vec3(self.object, "object", allow_none=True))


@dataclass(frozen=True)
class PlannerOutput:
    """Predicted next hand positions (m), their velocities (m/s) and phase probabilities
    (reach, transfer, retreat)."""

    time_s: float
    left: NDArray[np.float64]
    right: NDArray[np.float64]
    velocity_left: NDArray[np.float64]
    velocity_right: NDArray[np.float64]
    phase: NDArray[np.float64]


class Planner(ABC):
    """The step interface both controllers implement."""

    rate_hz: float

    @property
    @abstractmethod
    def limits(self) -> PlanLimits:
        """The bounds on the plan of the current handover (fixed until the next ``reset``)."""

    @abstractmethod
    def reset(self, limits: PlanLimits | None = None) -> None:
        """Forget everything; the next step starts a new handover, bounded by ``limits``
        (default: the limits the planner was built with)."""

    @abstractmethod
    def step(self, obs: PlannerInput) -> PlannerOutput:
        """Consume one observation, return the next hand targets."""


def _finite(v: NDArray[np.float64]) -> bool:
    """Whether every entry of a 3-vector is finite: ``np.isfinite(v).all()`` costs six times
    more per call, and the planners ask this several times a step."""
    return all(map(math.isfinite, v.tolist()))


def _advanced(position: NDArray[np.float64], velocity: NDArray[np.float64], dt_s: float) -> NDArray[np.float64]:
    """``position + velocity * dt_s``, in plain floats: the same operations per entry, and
    on a 3-vector cheaper than the two numpy calls."""
    return np.array([p + v * dt_s for p, v in zip(position.tolist(), velocity.tolist())])


class _HoldLast:
    """Replaces non-finite vectors by the last finite one seen (None before any)."""

    def __init__(self) -> None:
        self.value: NDArray[np.float64] | None = None

    def __call__(self, v: NDArray[np.float64] | None) -> NDArray[np.float64] | None:
        if v is not None and _finite(v):
            self.value = v
        return self.value


class IntegratingPlanner(Planner):
    """Shared missing-data handling and plan integration; subclasses provide the velocity law."""

    def __init__(self, rate_hz: float, prior: NDArray[np.float64], limits: PlanLimits) -> None:
        if not rate_hz > 0:
            raise ValueError("rate_hz must be positive")
        self.rate_hz = rate_hz
        self._built_limits = limits
        self._prior = prior
        self.reset()

    @property
    def limits(self) -> PlanLimits:
        return self._limits

    def reset(self, limits: PlanLimits | None = None) -> None:
        self._limits = self._built_limits if limits is None else limits
        self._held = {k: _HoldLast() for k in ("rl", "rr")}
        self._plan: dict[str, NDArray[np.float64] | None] = {"left": None, "right": None}
        self._last_phase = self._prior.copy()
        self._last_velocity = {"left": np.zeros(3), "right": np.zeros(3)}

    def _robot_hand(self, side: str, measured: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Where one robot hand's next prediction starts: the last prediction, pulled back to
        within ``max_lead_m`` of the measurement (the measurement before any prediction, the
        prediction when the measurement is missing). The velocity laws see this point too,
        exactly as in the offline rollout, where plan and robot coincide."""
        plan = self._plan[side]
        if not _finite(measured):
            return plan
        if plan is None:
            return measured
        lead = plan - measured
        dist = vector_norm(lead)
        max_lead_m = self.limits.max_lead_m
        return plan if dist <= max_lead_m else measured + lead * (max_lead_m / dist)

    def step(self, obs: PlannerInput) -> PlannerOutput:
        rl, rr = self._held["rl"](obs.receiver_left), self._held["rr"](obs.receiver_right)
        left, right = self._robot_hand("left", obs.robot_left), self._robot_hand("right", obs.robot_right)
        if left is None or right is None:
            nan, zero = np.full(3, np.nan), np.zeros(3)
            return PlannerOutput(obs.time_s, nan, nan, zero, zero, self._last_phase.copy())
        if rl is None or rr is None:
            v_left, v_right, phase = np.zeros(3), np.zeros(3), self._last_phase.copy()
        else:
            obj = obs.object if obs.object is not None and _finite(obs.object) else 0.5 * (left + right)
            v_left, v_right, phase = self._velocities(rl, rr, left, right, obj, obs)
            if obs.robot_holds and obs.contact_x_m is not None:
                v_left, v_right = self._approach_limited(v_left, v_right, rl, rr, obj, obs.contact_x_m)
        v_left, v_right = self._accel_limited("left", v_left), self._accel_limited("right", v_right)
        v_left, v_right = self._braked_before_walls(left, right, v_left, v_right)
        dt_s = 1.0 / self.rate_hz
        next_left, next_right = _advanced(left, v_left, dt_s), _advanced(right, v_right, dt_s)
        self._plan = {"left": next_left, "right": next_right}
        self._last_phase = phase
        return PlannerOutput(obs.time_s, next_left, next_right, v_left, v_right, phase)

    def _approach_limited(self, v_left: NDArray[np.float64], v_right: NDArray[np.float64],
                          rl: NDArray[np.float64], rr: NDArray[np.float64], obj: NDArray[np.float64],
                          contact_x_m: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Both hands scaled alike (the grip is kept) so the object's x speed toward the
        receiver's nearer hand is at most the remaining gap / ``approach_time_s``."""
        if self.limits.approach_time_s is None:
            return v_left, v_right
        gap_m = max(float(min(rl[0], rr[0]) - obj[0]) - contact_x_m, 0.0)
        allowed_mps = gap_m / self.limits.approach_time_s
        toward_mps = max(float(v_left[0]), float(v_right[0]))
        if toward_mps <= allowed_mps:
            return v_left, v_right
        scale = allowed_mps / toward_mps
        return v_left * scale, v_right * scale

    def _braked_before_walls(self, left: NDArray[np.float64], right: NDArray[np.float64],
                             v_left: NDArray[np.float64], v_right: NDArray[np.float64],
                             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Both hands scaled alike so neither heads for a workspace wall faster than it can
        stop before it at ``max_accel_mps2``. Per coordinate in plain floats: the same
        operations as on 3-vectors, without two dozen numpy calls every step."""
        workspace, accel = self.limits.workspace_m, self.limits.max_accel_mps2
        if workspace is None or accel is None:
            return v_left, v_right
        half_step = 0.5 * accel / self.rate_hz
        scale = 1.0
        for position, velocity, (lower, upper) in zip((left, right), (v_left, v_right), workspace):
            for p, v, lo, hi in zip(position.tolist(), velocity.tolist(), lower, upper):
                room_m = max(hi - p if v > 0 else p - lo, 0.0)
                # stopping in room_m with steps of dt: v^2 / 2a + v dt / 2 <= room, and one step never crosses
                allowed_mps = min(math.sqrt(2.0 * accel * room_m + half_step**2) - half_step, room_m * self.rate_hz)
                if abs(v) > allowed_mps:
                    scale = min(scale, allowed_mps / abs(v))
        if scale < 1.0:
            for side, velocity in (("left", v_left), ("right", v_right)):
                self._last_velocity[side] = velocity * scale
        return v_left * scale, v_right * scale

    def _accel_limited(self, side: str, velocity: NDArray[np.float64]) -> NDArray[np.float64]:
        """``velocity`` moved from the hand's last planned velocity by at most max_accel x dt."""
        if self.limits.max_accel_mps2 is not None:
            last = self._last_velocity[side]
            change = velocity - last
            norm = vector_norm(change)
            max_change = self.limits.max_accel_mps2 / self.rate_hz
            if norm > max_change:
                velocity = last + change * (max_change / norm)
        self._last_velocity[side] = velocity
        return velocity

    @abstractmethod
    def _velocities(self, rl: NDArray[np.float64], rr: NDArray[np.float64], left: NDArray[np.float64],
                    right: NDArray[np.float64], obj: NDArray[np.float64],
                    obs: PlannerInput) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(velocity_left, velocity_right, phase) for finite inputs (the receiver's and robot's
        hands with missing values already replaced, the object or its stand-in); ``obs`` for
        the rest of the observation."""
