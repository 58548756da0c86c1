"""Every pipeline stage by the service that runs it, built from a configuration tree.

One module for all four, so it loads all their dependencies (CVXPY for grip, PlaCo for
ik): for what may build any of them (``handover check``, ``services.chain``), never for
a service process of one stage, which imports its own stage module.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from shared.errors import ConfigError
from shared.stages.base import Stage
from shared.stages.grip import grip_stage
from shared.stages.ik import ik_stage
from shared.stages.planning import baseline_stage, hsmm_stage

BUILDERS: dict[str, Callable[[dict[str, Any]], Stage]] = {
    "hsmm": hsmm_stage, "baseline": baseline_stage, "grip": grip_stage, "ik": ik_stage}


def build_stage(service: str, tree: dict[str, Any]) -> Stage:
    """The stage the service named ``service`` runs with ``tree``."""
    builder = BUILDERS.get(service)
    if builder is None:
        raise ConfigError(f"no stage for service {service!r}; stage services: {', '.join(BUILDERS)}")
    return builder(tree)
