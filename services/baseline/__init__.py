"""baseline: the paper's comparison controller, hands straight toward the receiver's hands."""

from __future__ import annotations

import argparse
from typing import Any

HELP = "baseline planner (straight toward the receiver's hands): mocap/receiver -> plan/hands"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No flags of its own: see baseline.* in config."""


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.stage_loop import run_stage
    from shared.stages.planning import baseline_stage

    return run_stage("baseline", baseline_stage(tree), tree)
