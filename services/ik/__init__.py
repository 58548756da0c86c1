"""ik: whole-body IK for both arms, and the gripper's release decision.

``plan/grip`` in, ``robot/command`` out, warm-started from ``robot/state``.
Every command is within joint limits and within one cycle's joint velocity of
the previous command whatever arrives: the IK step clamps its own output, and
a plan that arrives without a fresh measured state is not acted upon. While
the robot holds the object the IK also keeps the two hands' relative pose as
it was when the handover started, so the object is neither twisted nor
stretched; it lets go of that constraint when the grippers open.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

HELP = "PlaCo bimanual IK: plan/grip + robot/state -> robot/command"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No flags of its own: weights and margins live in config (ik.*, gripper.*, robot.*)."""


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    import time

    from shared.config import section
    from shared.contract import GripPlan, HandoverStart, RobotCommand, RobotState
    from shared.episode import EpisodeGate
    from shared.gripper_policy import GripperConfig, GripperPolicy
    from shared.kinematics import BimanualIK, IkConfig
    from shared.robot import MountConfig
    from shared.runtime import ControlConfig, service_node

    mount = section(tree, "robot", MountConfig)
    ik = BimanualIK(dataclasses.replace(section(tree, "ik", IkConfig), mount=mount))
    gripper = GripperPolicy(section(tree, "gripper", GripperConfig))
    period_s = section(tree, "control", ControlConfig).period_s
    state: RobotState | None = None
    hold_pending = True  # capture the hands' relative pose from the next measured state
    gate = EpisodeGate()
    with service_node("ik", tree) as node:
        node.subscribe(GripPlan)
        node.subscribe(RobotState)
        node.subscribe(HandoverStart)
        publish = node.publisher(RobotCommand)
        for message in gate.screen(node.messages(), node.counters):
            match message:
                case HandoverStart():
                    gripper.reset()
                    ik.reset()
                    state, hold_pending = None, True
                case RobotState() as measured:
                    state = measured
                    if hold_pending and all(state.held_by_robot or (False,)):
                        ik.hold(state.q)
                        hold_pending = False
                case GripPlan() as plan if state is not None:
                    opening_m = gripper.opening_m(
                        time_s=time.time(),
                        receiver_holds=state.held_by_receiver or (False, False),
                        phase=plan.phase,
                    )
                    if gripper.released:
                        ik.release()
                    result = ik.step(plan.left, plan.right, plan.grip, state.q, period_s)
                    if not (result.reached_left and result.reached_right):
                        node.counters.add("unreached")
                    publish.put(
                        RobotCommand(
                            q=result.q.tolist(),
                            gripper=[opening_m, opening_m],
                            reached=[result.reached_left, result.reached_right],
                            limited=result.limited,
                        ),
                        origin=plan.origin,
                    )
                case GripPlan():
                    node.counters.add("waiting_for_state")
    return 0
