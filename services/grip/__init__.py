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


def build_stage(tree: dict[str, Any]):
    """The grip stage this service runs with ``tree`` (``handover check`` rebuilds it too)."""
    from shared.config import section
    from shared.grip import GripConfig, GripStep
    from shared.stages import GripStage

    return GripStage(GripStep(section(tree, "grip", GripConfig)))


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.stage_loop import run_stage

    return run_stage("grip", build_stage(tree), tree)
