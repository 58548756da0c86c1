"""A human-motion model of one bimanual human-to-human handover, in the robot world frame.

Why a model and not noise: the HSMM must find something learnable, so the receiver
*reacts* to the giver (starts reaching after a delay, arrives when the object arrives),
the meeting point depends on both people's heights and arm spans, and every reach is a
minimum-jerk movement with a bell-shaped speed profile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.data.objects import HandoverObject

TRANSFER_DISTANCE_MARGIN_M = 0.20
TRANSFER_MAX_RELATIVE_SPEED_MPS = 0.15


@dataclass(frozen=True)
class Person:
    """A participant's anthropometrics (metres)."""

    height_m: float
    arm_span_m: float

    def __post_init__(self) -> None:
        if not 1.2 <= self.height_m <= 2.3:
            raise ValueError(f"height_m out of human range: {self.height_m}")
        if not 0.8 * self.height_m <= self.arm_span_m <= 1.2 * self.height_m:
            raise ValueError(f"arm_span_m implausible for height {self.height_m}: {self.arm_span_m}")

    @property
    def arm_length_m(self) -> float:
        """Shoulder-to-hand length: half the span minus half the shoulder width."""
        return 0.5 * self.arm_span_m - 0.11 * self.height_m


@dataclass(frozen=True)
class HandoverMotion:
    """World-frame trajectories (N, 3) of one handover plus per-frame phase (0/1/2)."""

    time_s: NDArray[np.float64]
    giver_left: NDArray[np.float64]
    giver_right: NDArray[np.float64]
    receiver_left: NDArray[np.float64]
    receiver_right: NDArray[np.float64]
    object: NDArray[np.float64]
    giver_lean_m: NDArray[np.float64]
    receiver_lean_m: NDArray[np.float64]
    standing_distance_m: float
    phase: NDArray[np.int64]


def min_jerk(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Minimum-jerk position profile on normalised time s in [0, 1] (clipped)."""
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _move(
    t: NDArray[np.float64], t0: float, dur: float, start: NDArray[np.float64],
    end: NDArray[np.float64], bump: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Min-jerk move start->end during [t0, t0+dur] with a curved path (bump at mid-way)."""
    s = (t - t0) / dur
    shape = min_jerk(s)[:, None]
    arc = np.sin(np.pi * np.clip(s, 0.0, 1.0))[:, None]
    return start + shape * (end - start) + arc * bump


def label_phases(
    time_s: NDArray[np.float64], giver_mid: NDArray[np.float64], receiver_mid: NDArray[np.float64]
) -> NDArray[np.int64]:
    """The dataset's rule: transfer where the hands are within 20 cm of their minimum
    distance and their relative speed is below 15 cm/s; reach before, retreat after.

    Only the contiguous run around the closest approach counts, so a pause far from the
    partner is never labelled transfer.
    """
    rel = giver_mid - receiver_mid
    dist = np.linalg.norm(rel, axis=1)
    speed = np.linalg.norm(np.gradient(rel, time_s, axis=0), axis=1)
    ok = (dist <= dist.min() + TRANSFER_DISTANCE_MARGIN_M) & (speed < TRANSFER_MAX_RELATIVE_SPEED_MPS)
    centre = int(np.argmin(dist))
    if not ok[centre]:
        candidates = np.flatnonzero(ok)
        centre = int(candidates[np.argmin(np.abs(candidates - centre))]) if candidates.size else centre
    start, stop = centre, centre
    while start > 0 and ok[start - 1]:
        start -= 1
    while stop < len(ok) - 1 and ok[stop + 1]:
        stop += 1
    phase = np.zeros(len(time_s), dtype=np.int64)
    phase[start : stop + 1] = 1
    phase[stop + 1 :] = 2
    return phase


def simulate_handover(
    rng: np.random.Generator, giver: Person, receiver: Person, obj: HandoverObject, rate_hz: float
) -> HandoverMotion:
    """One handover: giver carries the object to a meeting point, both hold, receiver takes it."""
    reach_m = giver.arm_length_m + receiver.arm_length_m
    distance_m = float(np.clip(0.8 * reach_m * rng.uniform(0.9, 1.05) + 0.3 * obj.depth_m, 0.9, 1.5))
    share = giver.arm_length_m / (giver.arm_length_m + receiver.arm_length_m)
    meet = np.array([
        share * distance_m + rng.normal(0.0, 0.03),
        rng.normal(0.0, 0.04),
        0.29 * (giver.height_m + receiver.height_m) + rng.normal(0.0, 0.03),
    ])
    half_w, quarter_d = 0.5 * obj.width_m, 0.25 * obj.depth_m
    lateral = np.array([0.0, half_w, 0.0])
    along = np.array([quarter_d, 0.0, 0.0])

    t_pre = rng.uniform(0.15, 0.3)
    reach_s = rng.uniform(0.9, 1.3)
    delay_s = rng.uniform(0.25, 0.45)
    arrive_r = t_pre + reach_s + rng.normal(0.0, 0.03)
    t_hold = max(t_pre + reach_s, arrive_r)
    hold_s = rng.uniform(0.35, 0.7)
    t_release = t_hold + hold_s
    g_ret_s, r_ret_s = rng.uniform(0.8, 1.1), rng.uniform(0.9, 1.2)
    r_ret_delay = rng.uniform(0.0, 0.1)
    total_s = t_release + max(g_ret_s, r_ret_delay + r_ret_s) + rng.uniform(0.1, 0.25)
    t = np.arange(0.0, total_s, 1.0 / rate_hz)

    obj_start = np.array([0.22 + rng.uniform(-0.03, 0.03), rng.normal(0.0, 0.02), 0.55 * giver.height_m]) + along
    obj_meet = meet
    obj_hold_end = meet + np.array([0.02, 0.0, rng.normal(0.0, 0.01)])
    obj_carry = np.array([distance_m - 0.32 - quarter_d, rng.normal(0.0, 0.02), 0.6 * receiver.height_m])
    g_rest = np.array([0.12, 0.0, 0.5 * giver.height_m])
    g_rest_half = np.array([0.0, 0.2 * giver.height_m / 1.75, 0.0])
    r_rest = np.array([distance_m - 0.18, 0.0, 0.48 * receiver.height_m])
    r_rest_half = np.array([0.0, 0.2 * receiver.height_m / 1.75, 0.0])

    bump_g = np.array([0.0, 0.0, rng.uniform(0.0, 0.05)])
    bump_r = np.array([0.0, 0.0, rng.uniform(0.0, 0.06)])
    # Object centre: giver reach, small drift while both hold, then the receiver's carry.
    reach_obj = _move(t, t_pre, reach_s, obj_start, obj_meet, bump_g)
    hold_obj = _move(t, t_hold, hold_s, obj_meet, obj_hold_end, np.zeros(3))
    carry_obj = _move(t, t_release + r_ret_delay, r_ret_s, obj_hold_end, obj_carry, np.zeros(3))
    obj_pos = np.where((t < t_hold)[:, None], reach_obj, np.where((t < t_release + r_ret_delay)[:, None], hold_obj, carry_obj))

    giver_retreat = _move(t, t_release, g_ret_s, obj_hold_end - along, g_rest, np.array([0.0, 0.0, 0.03]))
    holding_g = (t < t_release)[:, None]
    g_mid = np.where(holding_g, obj_pos - along, giver_retreat)
    g_left = g_mid + np.where(holding_g, lateral, _blend(t, t_release, g_ret_s, lateral, g_rest_half))
    g_right = g_mid - np.where(holding_g, lateral, _blend(t, t_release, g_ret_s, lateral, g_rest_half))

    r_reach = _move(t, t_pre + delay_s, arrive_r - t_pre - delay_s, r_rest, obj_meet + along, bump_r)
    holding_r = (t >= t_hold)[:, None]
    r_mid = np.where(holding_r, obj_pos + along, r_reach)
    r_half = np.where(holding_r, lateral, _blend(t, t_pre + delay_s, arrive_r - t_pre - delay_s, r_rest_half, lateral))
    # Face to face: the receiver's right hand is on the giver's left (+y) side.
    r_right, r_left = r_mid + r_half, r_mid - r_half

    g_lean = 0.06 * min_jerk((t - t_pre) / reach_s) * (1 - min_jerk((t - t_release) / g_ret_s))
    r_lean = 0.06 * min_jerk((t - t_pre - delay_s) / reach_s) * (1 - min_jerk((t - t_release) / r_ret_s))
    phase = label_phases(t, 0.5 * (g_left + g_right), 0.5 * (r_left + r_right))
    return HandoverMotion(t, g_left, g_right, r_left, r_right, obj_pos, g_lean, r_lean, distance_m, phase)


def _blend(t: NDArray[np.float64], t0: float, dur: float, a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Min-jerk blend from vector a to vector b over [t0, t0+dur]."""
    return a + min_jerk((t - t0) / dur)[:, None] * (b - a)
