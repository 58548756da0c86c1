"""The synthetic receiver's body: shoulders, reach and the lean that extends it.

Segment ratios (fractions of stature H) follow Drillis & Contini (1966) as
tabulated in Winter, *Biomechanics and Motor Control of Human Movement*:
shoulder joint height 0.818 H, hip (greater trochanter) height 0.530 H, hand
length 0.108 H. The shoulder joint centres are taken 0.18 H apart (biacromial
breadth ~0.23 H less the joint inset). The grip point (palm centre) sits 0.6
hand lengths behind the fingertip, so an arm reaches
``span/2 - separation/2 - 0.6 * hand`` from its shoulder; a safety margin is
taken off. When a target is beyond that, the trunk pitches forward about the
hip, up to ``max_lean_rad``, which is what lets a 1.95 m person take an object
at 1.0 m without stepping, and keeps a 1.55 m person upright at 1.2 m.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.mocap.receiver_params import ReceiverParams
from shared.vectors import row_lengths

SHOULDER_HEIGHT_RATIO = 0.818
HIP_HEIGHT_RATIO = 0.530
SHOULDER_SEPARATION_RATIO = 0.18
HAND_LENGTH_RATIO = 0.108
GRIP_FROM_FINGERTIP_HANDS = 0.6
REACH_MARGIN_M = 0.03
REST_HEIGHT_RATIO = 0.48
CARRY_HEIGHT_RATIO = 0.64
CARRY_FORWARD_M = 0.28
LEAN_STEPS = 36


@dataclass(frozen=True, eq=False)
class ReachSolution:
    """Hand targets after the reach limit, the lean used, and whether both were reachable."""

    hands: NDArray[np.float64]
    """(2, 3): the left hand's target, then the right's [m]."""
    lean_rad: float
    reachable: bool

    @property
    def left(self) -> NDArray[np.float64]:
        return self.hands[0]

    @property
    def right(self) -> NDArray[np.float64]:
        return self.hands[1]


class ReceiverBody:
    """Geometry of one receiver standing at ``standing_distance_m`` facing the robot (-x)."""

    def __init__(self, params: ReceiverParams) -> None:
        height_m = params.height_m
        separation_m = SHOULDER_SEPARATION_RATIO * height_m
        self.reach_m = (
            float(params.arm_span_m) / 2.0
            - separation_m / 2.0
            - GRIP_FROM_FINGERTIP_HANDS * HAND_LENGTH_RATIO * height_m
            - REACH_MARGIN_M
        )
        self._x_m = params.standing_distance_m
        self._hip_z_m = HIP_HEIGHT_RATIO * height_m
        self._trunk_m = (SHOULDER_HEIGHT_RATIO - HIP_HEIGHT_RATIO) * height_m
        # Receiver faces -x: its left shoulder is on the -y side.
        self._shoulder_y_m = params.lateral_offset_m + np.array([-separation_m / 2.0, separation_m / 2.0])
        self._leans_rad = np.linspace(0.0, params.max_lean_rad, LEAN_STEPS)
        self._lean_shoulders = self.shoulders(self._leans_rad)  # (L, 2, 3), searched by ``solve``
        self._upright_shoulders = self._lean_shoulders[0]  # (2, 3)
        rest_x_m = self._x_m - 0.08
        rest_z_m = REST_HEIGHT_RATIO * height_m
        self.rest_left = np.array([rest_x_m, self._shoulder_y_m[0] - 0.02, rest_z_m])
        self.rest_right = np.array([rest_x_m, self._shoulder_y_m[1] + 0.02, rest_z_m])
        self.carry_centre = np.array(
            [self._x_m - CARRY_FORWARD_M, params.lateral_offset_m, CARRY_HEIGHT_RATIO * height_m]
        )

    def shoulders(self, leans_rad: NDArray[np.float64]) -> NDArray[np.float64]:
        """Shoulder centres (L, 2 hands, 3) for each forward trunk pitch in ``leans_rad`` (L,)."""
        leans = np.atleast_1d(np.asarray(leans_rad, dtype=np.float64))
        out = np.empty(leans.shape + (2, 3))
        out[..., 0] = (self._x_m - self._trunk_m * np.sin(leans))[:, None]
        out[..., 1] = self._shoulder_y_m
        out[..., 2] = (self._hip_z_m + self._trunk_m * np.cos(leans))[:, None]
        return out

    def solve(self, left: NDArray[np.float64], right: NDArray[np.float64]) -> ReachSolution:
        """Least lean that puts both targets in reach, else the best lean and clamped targets.

        Upright first: most targets are in reach without a lean, and the (L, 2, 3) search
        over every lean costs several times more (it runs once or twice per mocap frame)."""
        targets = np.array([left, right], dtype=np.float64)
        upright = self._upright_shoulders
        offsets = targets - upright
        if row_lengths(offsets).max() <= self.reach_m:
            clamped = upright + offsets  # as the search's clamp at scale 1 rounds it, to the bit
            return ReachSolution(hands=clamped, lean_rad=float(self._leans_rad[0]), reachable=True)
        shoulders = self._lean_shoulders
        excess_m = row_lengths(targets - shoulders).max(axis=-1) - self.reach_m
        feasible = np.flatnonzero(excess_m <= 0.0)
        index = int(feasible[0]) if feasible.size else int(excess_m.argmin())
        offsets = targets - shoulders[index]
        distances_m = row_lengths(offsets)[:, None]
        scale = np.minimum(1.0, self.reach_m / np.maximum(distances_m, 1e-9))
        clamped = shoulders[index] + offsets * scale
        return ReachSolution(hands=clamped, lean_rad=float(self._leans_rad[index]), reachable=bool(feasible.size))
