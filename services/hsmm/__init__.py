"""hsmm: the learned controller. Predicts the giver's hands from the receiver's motion."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

HELP = "HSMM + GMR planner: mocap/receiver + robot/state -> plan/hands"


@dataclass(frozen=True)
class HsmmServiceConfig:
    """Which trained model to run (relative paths are from the repository root)."""

    model: str = "models/hsmm/default.npz"
    max_speed_mps: float = 1.2


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", type=Path, default=None, help="trained model (.npz); default: hsmm.model")


def build_stage(tree: dict[str, Any]):
    """The planning stage this service runs with ``tree`` (``handover check`` rebuilds it too)."""
    from services.planning import plan_limits, planning_stage
    from shared.config import REPO_ROOT, section
    from shared.learning import HsmmPlanner, load_model
    from shared.runtime import ControlConfig

    config = section(tree, "hsmm", HsmmServiceConfig)
    path = Path(config.model)
    model = load_model(path if path.is_absolute() else REPO_ROOT / path)
    rate_hz = section(tree, "control", ControlConfig).rate_hz
    planner = HsmmPlanner(model, rate_hz, config.max_speed_mps, limits=plan_limits(tree))
    return planning_stage("hsmm", planner, tree)


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.stage_loop import run_stage
    from shared.config import set_dotted

    if args.model is not None:  # the tree is what the service announces it ran with
        set_dotted(tree, "hsmm.model", str(args.model.resolve()))
    return run_stage("hsmm", build_stage(tree), tree)
