"""A person to draw around the tracked hands: head, trunk, legs and two-link arms.

Only hands are tracked, so the figure is built from the receiver's stature and
where they stand (:class:`Stance`), with the same body model the synthetic receiver
moves by (:class:`~shared.mocap.receiver_body.ReceiverBody`: shoulders, trunk lean
about the hips). Each arm is an upper arm and a forearm meeting at an elbow that
hangs down and outward, as a relaxed arm does; a hand beyond reach leaves the arm
straight toward it. Segment ratios of stature follow Drillis & Contini (1966) as
tabulated in Winter, *Biomechanics and Motor Control of Human Movement*: head
centre 0.935 H, knee 0.285 H, ankle 0.039 H, upper arm 0.186 H, forearm 0.146 H
(plus half a hand, 0.054 H, to the palm the hands are tracked at).

It is a picture, not a collision model: the simulator draws it into its renders
and the viewer into its scene; the physics keeps its palm proxies only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.mocap.receiver_body import HIP_HEIGHT_RATIO, SHOULDER_HEIGHT_RATIO, ReceiverBody
from shared.mocap.receiver_params import ReceiverParams

HEAD_CENTRE_RATIO = 0.935
HEAD_RADIUS_RATIO = 0.062
ANKLE_HEIGHT_RATIO = 0.039
UPPER_ARM_RATIO = 0.186
FOREARM_TO_PALM_RATIO = 0.146 + 0.054
HIP_SEPARATION_RATIO = 0.10
SIDES = ("left", "right")
SKIN_RGBA = (0.93, 0.74, 0.60, 1.0)
SHIRT_RGBA = (0.22, 0.42, 0.68, 1.0)
TROUSERS_RGBA = (0.22, 0.22, 0.27, 1.0)


@dataclass(frozen=True)
class Stance:
    """Who is drawn: stature [m] and the floor point under the shoulder line's centre [m]
    (x toward the receiver, as ``ReceiverParams.standing_distance_m`` and
    ``lateral_offset_m``). The defaults stand in when a source does not say."""

    height_m: float = 1.75
    standing_x_m: float = 0.95
    lateral_y_m: float = 0.0

    @classmethod
    def reported(cls, height_m: float | None, stand: Sequence[float] | None) -> Stance:
        """From ``mocap/receiver``'s optional ``height_m`` and ``stand``; defaults for what is absent."""
        default = cls()
        x_m, y_m = stand if stand is not None else (default.standing_x_m, default.lateral_y_m)
        return cls(default.height_m if height_m is None else height_m, x_m, y_m)


@dataclass(frozen=True, eq=False)
class Segment:
    """A capsule from ``start`` to ``end`` [m] (a sphere when they coincide)."""

    name: str
    start: NDArray[np.float64]
    end: NDArray[np.float64]
    radius_m: float


def segment_rgba(name: str) -> tuple[float, float, float, float]:
    """The figure's colours, the same in the sim's videos and the viewer: skin where a
    person shows it, a shirt, trousers."""
    if name in ("head", "neck") or name.endswith("forearm"):
        return SKIN_RGBA
    return TROUSERS_RGBA if name.endswith("leg") else SHIRT_RGBA


def _elbow(shoulder: NDArray, hand: NDArray, outward: NDArray, upper_m: float, lower_m: float) -> NDArray:
    """Where a two-link arm of these lengths bends to put the palm at ``hand``."""
    reach = hand - shoulder
    distance_m = float(np.linalg.norm(reach))
    if distance_m < 1e-6:
        return shoulder + np.array([0.0, 0.0, -upper_m])
    axis = reach / distance_m
    if distance_m >= upper_m + lower_m:
        return shoulder + axis * upper_m
    distance_m = max(distance_m, abs(upper_m - lower_m) + 1e-6)
    along_m = (upper_m**2 - lower_m**2 + distance_m**2) / (2.0 * distance_m)
    out_m = np.sqrt(max(upper_m**2 - along_m**2, 0.0))
    pole = np.array([0.0, 0.0, -1.0]) + 0.25 * outward  # elbows hang down and a little outward
    pole -= axis * float(pole @ axis)
    norm = float(np.linalg.norm(pole))
    pole = pole / norm if norm > 1e-9 else np.array([0.0, 0.0, -1.0])
    return shoulder + axis * along_m + pole * out_m


def figure_segments(stance: Stance, left: ArrayLike, right: ArrayLike) -> tuple[Segment, ...]:
    """The figure's capsules for palms at ``left`` / ``right`` (3,) [m], robot world frame."""
    h = stance.height_m
    body = ReceiverBody(ReceiverParams(height_m=float(np.clip(h, 1.5, 2.0)),
                                       standing_distance_m=float(np.clip(stance.standing_x_m, 0.5, 2.0)),
                                       lateral_offset_m=float(np.clip(stance.lateral_y_m, -0.5, 0.5))))
    hands = np.stack([np.asarray(left, dtype=float), np.asarray(right, dtype=float)])
    lean_rad = body.solve(hands[0], hands[1]).lean_rad
    shoulders = body.shoulders(np.array([lean_rad]))[0]
    trunk_up = np.array([-np.sin(lean_rad), 0.0, np.cos(lean_rad)])
    hip = np.array([stance.standing_x_m, stance.lateral_y_m, HIP_HEIGHT_RATIO * h])
    neck = shoulders.mean(axis=0)
    head = hip + trunk_up * (HEAD_CENTRE_RATIO - HIP_HEIGHT_RATIO) * h
    segments = [
        Segment("head", head, head, HEAD_RADIUS_RATIO * h),
        Segment("neck", neck, head - trunk_up * HEAD_RADIUS_RATIO * h, 0.025 * h),
        Segment("trunk", hip + trunk_up * 0.04 * h, neck - trunk_up * 0.04 * h, 0.075 * h),
        Segment("shoulders", shoulders[0], shoulders[1], 0.035 * h),
    ]
    for i, side in enumerate(SIDES):
        outward = np.array([0.0, -1.0 if side == "left" else 1.0, 0.0])  # the receiver faces -x
        hip_joint = hip + outward * HIP_SEPARATION_RATIO * h / 2
        ankle = np.array([hip_joint[0], hip_joint[1], ANKLE_HEIGHT_RATIO * h])
        elbow = _elbow(shoulders[i], hands[i], outward, UPPER_ARM_RATIO * h, FOREARM_TO_PALM_RATIO * h)
        segments += [
            Segment(f"{side}_leg", hip_joint, ankle, 0.045 * h),
            Segment(f"{side}_upper_arm", shoulders[i], elbow, 0.026 * h),
            Segment(f"{side}_forearm", elbow, hands[i], 0.021 * h),
        ]
    return tuple(segments)
