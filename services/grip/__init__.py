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
    from services.stage_loop import run_stage
    from shared.stages.grip import grip_stage

    return run_stage("grip", grip_stage(tree), tree)
