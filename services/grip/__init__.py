"""grip: keeps the grip width constant while following the predicted hands.

``plan/hands`` in, ``plan/grip`` out. The grip vector restarts from the
measured robot hands at the first ``robot/state`` and after every
``event/handover_start``.
"""

from __future__ import annotations

import argparse
from typing import Any

HELP = "grip-width QP: plan/hands + robot/state -> plan/grip"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No flags of its own: limits and solver live in config (grip.*)."""


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from shared.config import section
    from shared.contract import GripPlan, HandoverStart, HandsPlan, RobotState
    from shared.episode import EpisodeGate
    from shared.grip import GripConfig
    from shared.grip.step import GripStep
    from shared.runtime import service_node

    step = GripStep(section(tree, "grip", GripConfig))
    needs_reset = True
    gate = EpisodeGate()
    with service_node("grip", tree) as node:
        node.subscribe(HandsPlan)
        node.subscribe(RobotState)
        node.subscribe(HandoverStart)
        publish = node.publisher(GripPlan)
        for message in gate.screen(node.messages(), node.counters):
            match message:
                case HandoverStart():
                    needs_reset = True
                case RobotState(hands=hands) if needs_reset:
                    step.reset(hands.left, hands.right)
                    needs_reset = False
                case HandsPlan() as plan if not needs_reset:
                    result = step.step(plan.left, plan.right)
                    publish.put(
                        GripPlan(
                            left=result.left.tolist(),
                            right=result.right.tolist(),
                            grip=result.grip.tolist(),
                            status=str(result.status),
                            phase=plan.phase,
                            width_error_m=result.width_error_m,
                        ),
                        origin=plan.origin,
                    )
                case HandsPlan():
                    node.counters.add("waiting_for_state")
    return 0
