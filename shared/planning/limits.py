"""What bounds the planned hands, and how those bounds are built for one handover.

``PlanLimits`` is what a planner obeys (see its docstring). The rules that make them
live here too, so the planner services only pass messages: the base limits come from
``planning.*`` and the grip stage's workspace boxes (``plan_limits``); at every
``event/handover_start`` the announced object's depth moves the workspace's near wall
forward (a deep object's back stays clear of the arms) and says where the receiver's
hands touch it (``handover_limits``). A planner keeps one ``PlanLimits`` for a whole
handover: it gets them in ``reset``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, NamedTuple

from shared.config import section
from shared.contract import HandoverStart
from shared.errors import ConfigError
from shared.grip.config import GripConfig, Vec3
from shared.receiver_palm import PALM_HALF_LENGTH_M


DEFAULT_MAX_LEAD_M = 0.05
"""How far the plan may lead the measured hands unless configured (``planning.plan_lead_m``).

The measured hands are always behind the plan by its speed times the loop's lag (bus,
stages, the arms following their stream): 10-25 ms p50-p99 here, 100 ms on a loaded
machine. A lead bound of L caps the plan's speed at L / lag, so at 1 cm the HSMM's reach
ran at 0.45-0.6 of a human giver's pace, varying with the machine's load; 5 cm caps nothing
below 2 m/s at 25 ms and still re-anchors a blocked arm's plan within 5 cm."""


@dataclass(frozen=True)
class PlanLimits:
    """Bounds on the planned hands, whatever the velocity law asks (m, s).

    max_lead_m: how far the plan may run ahead of the measured hands before the next
        step's v x dt is added. A PD-servoed arm trails its command by ~speed x 0.1 s
        (the simulated Panda without ``sim.velocity_feedforward``), so at 50 Hz 1 cm
        allows ~0.2 m/s; the IK (one QP per cycle, joint speed limits) reaches targets
        up to ~2 cm away exactly and farther ones only partly, which strains the grip.
    max_accel_mps2: largest change of a hand's planned velocity per second; None: no limit.
    approach_time_s: with ``PlannerInput.contact_x_m``, the object's speed toward the
        receiver's nearer hand is at most the remaining gap / this; None: no limit.
    workspace_m: per hand (left, right) the (lower, upper) corners of the box the grip
        stage keeps it in. With ``max_accel_mps2`` the hands brake before its walls (speed
        toward a wall at most what can stop in the room left) instead of being stopped at
        one within a cycle, which jerks a held object. None: no braking.
    """

    max_lead_m: float = DEFAULT_MAX_LEAD_M
    max_accel_mps2: float | None = None
    approach_time_s: float | None = None
    workspace_m: tuple[tuple[Vec3, Vec3], tuple[Vec3, Vec3]] | None = None

    def with_min_x(self, x_min_m: float) -> PlanLimits:
        """These limits with both workspace boxes starting no nearer the robot than ``x_min_m``
        (e.g. so that a deep held object's back stays clear of the arms); unchanged without boxes."""
        if self.workspace_m is None:
            return self
        boxes = tuple(((max(lower[0], x_min_m), lower[1], lower[2]), upper) for lower, upper in self.workspace_m)
        return dataclasses.replace(self, workspace_m=boxes)

    def __post_init__(self) -> None:
        if not self.max_lead_m > 0:
            raise ValueError("max_lead_m must be positive")
        for name in ("max_accel_mps2", "approach_time_s"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ValueError(f"{name} must be positive or None")



@dataclass(frozen=True)
class PlanningConfig:
    """What both planner services bound their plans with (``planning.*``, see PlanLimits).

    ``hand_contact_offset_m``: from a receiver hand's tracked point to the surface it
    touches the object with, along x (the simulated palm proxy's half-length); with the
    object's depth from ``event/handover_start`` it tells the approach limit where
    contact happens. ``object_clearance_m``: how far in front of the arms' base plane
    (x = 0) a held object's back face stays, so the hands' workspace starts at half the
    announced depth plus this (a 0.3 m deep stool pulled back to hands at x 0.20 m
    touches the upper arms and strains the grip 3 mm).
    """

    plan_lead_m: float = DEFAULT_MAX_LEAD_M
    max_accel_mps2: float | None = 4.0
    approach_time_s: float | None = 0.1
    hand_contact_offset_m: float = PALM_HALF_LENGTH_M
    object_clearance_m: float = 0.08

    def __post_init__(self) -> None:
        for name in ("hand_contact_offset_m", "object_clearance_m"):
            if not 0.0 <= getattr(self, name) <= 0.3:
                raise ConfigError(f"planning.{name}={getattr(self, name)} must be within [0, 0.3] m")
        try:
            self.limits()
        except ValueError as exc:
            raise ConfigError(f"planning: {exc}") from exc

    def limits(self, workspace_m: tuple | None = None) -> PlanLimits:
        return PlanLimits(self.plan_lead_m, self.max_accel_mps2, self.approach_time_s, workspace_m)


class HandoverLimits(NamedTuple):
    """The bounds of one handover: the planner's limits and where the receiver's hands
    touch the object (``PlannerInput.contact_x_m``; None: unknown, no approach limit)."""

    limits: PlanLimits
    contact_x_m: float | None


def plan_limits(tree: dict[str, Any]) -> PlanLimits:
    """The planners' limits: ``planning.*`` and, to brake before them, the grip stage's
    workspace boxes with its minimum height as their floor."""
    grip = section(tree, "grip", GripConfig)

    def box(lower: Vec3, upper: Vec3) -> tuple:
        return (lower[0], lower[1], max(lower[2], grip.z_min_m)), tuple(upper)

    workspace = (box(grip.left_lower_m, grip.left_upper_m), box(grip.right_lower_m, grip.right_upper_m))
    return section(tree, "planning", PlanningConfig).limits(workspace)


def handover_limits(base: PlanLimits, start: HandoverStart | None, config: PlanningConfig) -> HandoverLimits:
    """From the announced object's depth: ``base`` with the workspace kept far enough forward
    for it, and where the receiver's hands touch it (``base`` and None before any start)."""
    if start is None:
        return HandoverLimits(base, None)
    half_depth_m = 0.5 * start.detail.depth_m
    return HandoverLimits(base.with_min_x(half_depth_m + config.object_clearance_m),
                          half_depth_m + config.hand_contact_offset_m)
