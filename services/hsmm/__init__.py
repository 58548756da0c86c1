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
    transfer_coupling_s: float | None = 0.15


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--model", type=Path, default=None, help="trained model (.npz); default: hsmm.model")


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.planning import run_planner
    from shared.config import REPO_ROOT, section
    from shared.learning import load_model
    from shared.planning import HsmmPlanner, plan_limits
    from shared.runtime import ControlConfig

    config = section(tree, "hsmm", HsmmServiceConfig)
    path = args.model or Path(config.model)
    model = load_model(path if path.is_absolute() else REPO_ROOT / path)
    rate_hz = section(tree, "control", ControlConfig).rate_hz
    planner = HsmmPlanner(model, rate_hz, config.max_speed_mps, limits=plan_limits(tree),
                          transfer_coupling_s=config.transfer_coupling_s)
    return run_planner("hsmm", planner, tree)
