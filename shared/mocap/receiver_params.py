"""Parameters of the synthetic receiver, and a seeded factory of varied receivers.

The paper's pilot study found its model did not adapt to tall receivers; drawing
receivers of different heights, spans, speeds and hesitations makes that
weakness measurable in simulation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from shared.errors import ConfigError
from shared.receiver_palm import PALM_FACE_GAP_M, PALM_HALF_LENGTH_M, PALM_HALF_THICKNESS_M


def _check_range(name: str, value: float, low: float, high: float, unit: str) -> None:
    if not (math.isfinite(value) and low <= value <= high):
        raise ConfigError(f"{name} must be in [{low}, {high}] {unit}, got {value!r}")


@dataclass(frozen=True)
class GraspPoints:
    """Where the receiver's hands go relative to the object centre (robot world frame).

    The robot holds the object by its sides along y; the receiver takes it by the
    face nearer to it (+x, the receiver's side): each hand centre
    ``near_face_offset_m`` beyond that face (half a palm's length plus a few mm,
    so the palm touches the face rather than pushing into the object) and
    ``lateral_fraction`` of the half-width out from the centre. The palm is
    ``palm_half_thickness_m`` thick either side of its centre (the simulator's
    palm proxy, shared.receiver_palm). The receiver
    faces -x, so its left hand is on the -y side.
    """

    near_face_offset_m: float = round(PALM_HALF_LENGTH_M + PALM_FACE_GAP_M, 6)
    lateral_fraction: float = 0.6
    height_offset_m: float = 0.0
    palm_half_thickness_m: float = PALM_HALF_THICKNESS_M

    def __post_init__(self) -> None:
        _check_range("near_face_offset_m", self.near_face_offset_m, -0.3, 0.3, "m")
        _check_range("lateral_fraction", self.lateral_fraction, 0.0, 1.5, "")
        _check_range("height_offset_m", self.height_offset_m, -0.3, 0.3, "m")
        _check_range("palm_half_thickness_m", self.palm_half_thickness_m, 0.0, 0.05, "m")

    def offsets_m(
        self, half_width_m: float, half_depth_m: float = 0.0, *, rounded: bool = False
    ) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) hand offsets from the object centre [m].

        On a round object a palm centred ``lateral_m`` off the centre line meets
        the surface with its inner edge, ``palm_half_thickness_m`` nearer the line,
        at sqrt(r^2 - inner^2) in front of the centre rather than at r.
        """
        lateral_m = self.lateral_fraction * half_width_m
        inner_m = max(lateral_m - self.palm_half_thickness_m, 0.0)
        face_m = math.sqrt(max(half_depth_m**2 - inner_m**2, 0.0)) if rounded else half_depth_m
        forward_m = face_m + self.near_face_offset_m
        left = np.array([forward_m, -lateral_m, self.height_offset_m])
        right = np.array([forward_m, lateral_m, self.height_offset_m])
        return left, right


@dataclass(frozen=True)
class ReceiverParams:
    """One synthetic person. Lengths in metres, times in seconds.

    ``arm_span_m`` defaults to the height (span ~ stature). ``standing_distance_m``
    is the x of the receiver's shoulder line from the robot base plane (x = 0);
    ``lateral_offset_m`` shifts the person along y. ``handedness`` > 0 makes the
    right hand lead (start earlier by ``handedness * 0.1`` s), < 0 the left.
    ``variability`` jitters speed and hesitation per handover (seeded).
    ``carry_hold_s``: how long the retreated hands keep the object in front of the chest
    before resting (a person does not drop what they were just given; the cell needs
    the object held clear of the robot to count the handover).
    ``contact_tolerance_m``: within this distance of its grasp points a pair of hands that
    moves without getting closer is taken to be holding the object (it moves with them).
    The grasp points do not depend on the object's depth, which the receiver does not
    know, so palms meet the near face of a deep object up to about half its depth plus
    half a palm away from them (~0.18 m for the 0.39 m cardboard box).
    """

    height_m: float = 1.75
    arm_span_m: float | None = None
    approach_speed_m_s: float = 0.55
    hesitation_s: float = 0.53
    mid_reach_pause_s: float = 0.0
    standing_distance_m: float = 1.02
    lateral_offset_m: float = 0.0
    handedness: float = 0.0
    pause_between_s: float = 1.0
    carry_hold_s: float = 0.5
    hold_timeout_s: float = 3.0
    reach_timeout_s: float = 8.0
    arrival_tolerance_m: float = 0.02
    contact_tolerance_m: float = 0.2
    max_lean_rad: float = math.radians(35.0)
    variability: float = 0.1
    max_handovers: int | None = None
    default_object_m: tuple[float, float, float] = (0.5, 0.0, 1.1)
    default_half_width_m: float = 0.15
    grasp: GraspPoints = field(default_factory=GraspPoints)
    seed: int = 0

    def __post_init__(self) -> None:
        _check_range("height_m", self.height_m, 1.50, 2.00, "m")
        if self.arm_span_m is None:
            object.__setattr__(self, "arm_span_m", self.height_m)
        _check_range("arm_span_m", float(self.arm_span_m), 0.9 * self.height_m, 1.1 * self.height_m, "m")
        _check_range("approach_speed_m_s", self.approach_speed_m_s, 0.1, 2.0, "m/s")
        _check_range("hesitation_s", self.hesitation_s, 0.0, 5.0, "s")
        _check_range("mid_reach_pause_s", self.mid_reach_pause_s, 0.0, 5.0, "s")
        _check_range("standing_distance_m", self.standing_distance_m, 0.5, 2.0, "m")
        _check_range("lateral_offset_m", self.lateral_offset_m, -0.5, 0.5, "m")
        _check_range("handedness", self.handedness, -1.0, 1.0, "")
        _check_range("pause_between_s", self.pause_between_s, 0.0, 60.0, "s")
        _check_range("carry_hold_s", self.carry_hold_s, 0.0, 60.0, "s")
        _check_range("hold_timeout_s", self.hold_timeout_s, 0.1, 60.0, "s")
        _check_range("reach_timeout_s", self.reach_timeout_s, 0.5, 60.0, "s")
        _check_range("arrival_tolerance_m", self.arrival_tolerance_m, 0.001, 0.1, "m")
        _check_range("contact_tolerance_m", self.contact_tolerance_m, self.arrival_tolerance_m, 0.3, "m")
        _check_range("max_lean_rad", self.max_lean_rad, 0.0, math.radians(60.0), "rad")
        _check_range("variability", self.variability, 0.0, 0.5, "")
        _check_range("default_half_width_m", self.default_half_width_m, 0.0, 1.0, "m")
        if self.max_handovers is not None and self.max_handovers < 0:
            raise ConfigError(f"max_handovers must be >= 0 or None, got {self.max_handovers!r}")
        if len(self.default_object_m) != 3 or not all(map(math.isfinite, self.default_object_m)):
            raise ConfigError(f"default_object_m must be 3 finite numbers, got {self.default_object_m!r}")


@dataclass(frozen=True)
class ReceiverRanges:
    """Uniform ranges the factory draws varied receivers from (inclusive).

    Start and speed are the 10-90 % spans of the receivers of the demonstrations
    (``data/demos``, 28 handovers), measured by the estimator the likeness measures use
    (``shared.learning.likeness.hand_speeds``: a hand moves once it exceeds 5 cm/s): they
    start 0.57 s after the handover starts (median; 0.47-0.67 s, a minimum-jerk reach passes
    5 cm/s about 0.04 s after it starts, hence the hesitation below), 0.3 s after the giver,
    and cover their 0.38 m at 0.55 m/s from then to the transfer (0.42-0.70 m/s), peaking at
    0.98 m/s (0.75-1.35). A reach is one smooth movement: the mid-reach pause (a two-step
    staircase) is drawn only when a range for it is asked for. Standing distance: their hands
    rest 0.87-1.01 m (median 0.94) in front of the giver's frame, whose hands start 0.21 m out
    (markers; the robot's TCPs hold at 0.29 m, the markers' 7 cm holding offset ahead of them),
    and a receiver's rest hands are 0.08 m before its shoulder line. Closer, as 0.85-1.0 m was,
    the pair had 0.2 m less to close than people did and the handover came 0.25 s early."""

    height_m: tuple[float, float] = (1.55, 1.95)
    span_to_height: tuple[float, float] = (0.97, 1.05)
    approach_speed_m_s: tuple[float, float] = (0.42, 0.70)
    hesitation_s: tuple[float, float] = (0.43, 0.63)
    mid_reach_pause_s: tuple[float, float] = (0.0, 0.0)
    standing_distance_m: tuple[float, float] = (0.95, 1.09)
    lateral_offset_m: tuple[float, float] = (-0.05, 0.05)
    handedness: tuple[float, float] = (-1.0, 1.0)

    def __post_init__(self) -> None:
        for item in fields(self):
            low, high = getattr(self, item.name)
            if not (math.isfinite(low) and math.isfinite(high) and low <= high):
                raise ConfigError(f"range {item.name} must be (low, high) with low <= high, got {(low, high)!r}")


def varied_receiver_params(
    seed: int, count: int, ranges: ReceiverRanges | None = None, **fixed: object
) -> list[ReceiverParams]:
    """``count`` receivers drawn from ``ranges`` with one seeded generator.

    ``fixed`` overrides any ReceiverParams field for all of them (e.g.
    ``pause_between_s=0.5``); each receiver gets its own derived ``seed``.
    """
    if count < 0:
        raise ConfigError(f"count must be >= 0, got {count}")
    ranges = ranges or ReceiverRanges()
    rng = np.random.default_rng(seed)
    receivers = []
    for _ in range(count):
        height_m = float(rng.uniform(*ranges.height_m))
        drawn: dict[str, object] = {
            "height_m": height_m,
            "arm_span_m": height_m * float(rng.uniform(*ranges.span_to_height)),
            "approach_speed_m_s": float(rng.uniform(*ranges.approach_speed_m_s)),
            "hesitation_s": float(rng.uniform(*ranges.hesitation_s)),
            "mid_reach_pause_s": float(rng.uniform(*ranges.mid_reach_pause_s)),
            "standing_distance_m": float(rng.uniform(*ranges.standing_distance_m)),
            "lateral_offset_m": float(rng.uniform(*ranges.lateral_offset_m)),
            "handedness": float(rng.uniform(*ranges.handedness)),
            "seed": int(rng.integers(0, 2**31 - 1)),
        }
        receivers.append(ReceiverParams(**{**drawn, **fixed}))
    return receivers
