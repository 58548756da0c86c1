"""hsmm: the learned controller. Predicts the giver's hands from the receiver's motion."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

HELP = "HSMM + GMR planner: mocap/receiver + robot/state -> plan/hands"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", type=Path, default=None, help="trained model (.npz); default: hsmm.model")


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.stage_loop import run_stage
    from shared.config import set_dotted
    from shared.stages.planning import hsmm_stage

    if args.model is not None:  # the tree is what the service announces it ran with
        set_dotted(tree, "hsmm.model", str(args.model.resolve()))
    return run_stage("hsmm", hsmm_stage(tree), tree)
