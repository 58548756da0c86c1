"""baseline: the paper's comparison controller, hands straight toward the receiver's hands."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

HELP = "baseline planner (straight toward the receiver's hands): mocap/receiver -> plan/hands"


@dataclass(frozen=True)
class BaselineServiceConfig:
    """Speed limit and how far short of the receiver's hands it stops."""

    speed_limit_mps: float = 0.5
    standoff_m: float = 0.15


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """No flags of its own: see baseline.* in config."""


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.planning import run_planner
    from shared.config import section
    from shared.planning import BaselinePlanner, plan_limits
    from shared.runtime import ControlConfig

    config = section(tree, "baseline", BaselineServiceConfig)
    rate_hz = section(tree, "control", ControlConfig).rate_hz
    planner = BaselinePlanner(rate_hz, config.speed_limit_mps, config.standoff_m, limits=plan_limits(tree))
    return run_planner("baseline", planner, tree)
