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
from typing import Any

HELP = "PlaCo bimanual IK: plan/grip + robot/state -> robot/command"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No flags of its own: weights and margins live in config (ik.*, gripper.*, robot.*)."""


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.stage_loop import run_stage
    from shared.stages.ik import ik_stage

    return run_stage("ik", ik_stage(tree), tree)
