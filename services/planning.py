"""The loop shared by the hsmm and baseline services: one planner step per mocap frame.

``mocap/receiver`` + ``robot/state`` in, ``plan/hands`` out; the planner
restarts on ``event/handover_start`` and ignores what is still in flight from the
previous handover. The plan carries the mocap frame's
``origin`` so end-to-end latency can be measured downstream.

Both planners may run in one cell: a ``handover_start`` whose detail names a
``controller`` lets only that planner publish for the handover (the other keeps
stepping, so either can take the next one, and counts ``standby`` plans); without
the field every running planner publishes, as before.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from shared.config import section
from shared.contract import Event, HandsPlan, ReceiverHands, RobotState
from shared.episode import EpisodeGate
from shared.errors import ConfigError
from shared.grip import GripConfig
from shared.learning import PlanLimits, Planner, PlannerInput
from shared.runtime import service_node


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

    plan_lead_m: float = 0.01
    max_accel_mps2: float | None = 4.0
    approach_time_s: float | None = 0.1
    hand_contact_offset_m: float = 0.045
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


def plan_limits(tree: dict[str, Any]) -> PlanLimits:
    """The planners' limits: ``planning.*`` and, to brake before them, the grip stage's
    workspace boxes with its minimum height as their floor."""
    grip = section(tree, "grip", GripConfig)

    def box(lower: tuple[float, float, float], upper: tuple[float, float, float]) -> tuple:
        return (lower[0], lower[1], max(lower[2], grip.z_min_m)), tuple(upper)

    workspace = (box(grip.left_lower_m, grip.left_upper_m), box(grip.right_lower_m, grip.right_upper_m))
    return section(tree, "planning", PlanningConfig).limits(workspace)


def _for_object(base: PlanLimits, detail: dict[str, Any] | None,
                config: PlanningConfig) -> tuple[PlanLimits, float | None]:
    """From the announced object's depth: ``base`` with the workspace kept far enough forward
    for it, and where the receiver's hands touch it (``base`` and None without a depth)."""
    depth_m = (detail or {}).get("depth_m")
    if depth_m is None:
        return base, None
    half_depth_m = 0.5 * float(depth_m)
    return base.with_min_x(half_depth_m + config.object_clearance_m), half_depth_m + config.hand_contact_offset_m


def run_planner(service: str, planner: Planner, tree: dict[str, Any]) -> int:
    """Adapt ``planner`` to the bus until stopped."""
    config = section(tree, "planning", PlanningConfig)
    base_limits = planner.limits
    state: RobotState | None = None
    contact_x_m: float | None = None
    gate = EpisodeGate()
    active = True
    with service_node(service, tree) as node:
        node.subscribe(ReceiverHands)
        node.subscribe(RobotState)
        node.subscribe(Event, "handover_start")
        publish = node.publisher(HandsPlan)
        for message in gate.screen(node.messages(), node.counters):
            match message:
                case Event(detail=detail):
                    planner.reset()
                    planner.limits, contact_x_m = _for_object(base_limits, detail, config)
                    active = (detail or {}).get("controller", service) == service
                    state = None
                case RobotState() as measured:
                    state = measured
                case ReceiverHands() as frame if state is not None:
                    output = planner.step(
                        PlannerInput(
                            time_s=frame.stamp,
                            receiver_left=np.array(frame.left),
                            receiver_right=np.array(frame.right),
                            robot_left=np.array(state.hands.left),
                            robot_right=np.array(state.hands.right),
                            object=np.array(state.object.position),
                            robot_holds=True if state.held_by_robot is None else any(state.held_by_robot),
                            contact_x_m=contact_x_m,
                        )
                    )
                    if not (np.all(np.isfinite(output.left)) and np.all(np.isfinite(output.right))):
                        node.counters.add("no_prediction")
                        continue
                    if not active:
                        node.counters.add("standby")
                        continue
                    phase = np.clip(output.phase, 0.0, 1.0)
                    publish.put(
                        HandsPlan(
                            left=output.left.tolist(),
                            right=output.right.tolist(),
                            phase=(phase / phase.sum()).tolist(),
                            controller=service,
                        ),
                        origin=frame.origin,
                    )
                case ReceiverHands():
                    node.counters.add("waiting_for_state")
    return 0
