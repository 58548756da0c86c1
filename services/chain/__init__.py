"""chain: pipeline stages in one process, by default hsmm, grip and ik.

Each stage runs as its own service would (``services.stage_loop``): built by the same
code from the same configuration, publishing the same keys, with its own liveliness
token, ``stats/<service>`` and provenance, so ``handover list``, the recorder and
``handover check`` see hsmm, grip and ik as ever. What changes is the path between them:
a stage's output is published for everyone else and handed to the next stage in the
process directly, and ``robot/state`` is received once for all three. On a 2-core machine
that saved about a fifth of a core per cell and halved p99 at 120 Hz (docs/topology.md).

What it gives up: the stages no longer fail and restart one by one. A fault in one ends
the process, and with it the other stages and their state (the HSMM's filter, the grip
vector, the IK's held grip), as a restart of each would.
"""

from __future__ import annotations

import argparse
from typing import Any

HELP = "pipeline stages in one process (default hsmm,grip,ik): mocap/receiver + robot/state -> robot/command"
PROCESS = "chain"
DEFAULT_STAGES = ("hsmm", "grip", "ik")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--stages", default=",".join(DEFAULT_STAGES),
        help="comma-separated stage services in the order data flows through them: hsmm or baseline, "
             "grip, ik, or a part of that chain (default: %(default)s; hsmm's model: --set hsmm.model=FILE)")


def stage_names(text: str) -> list[str]:
    """The ``--stages`` list; ConfigError if it names none."""
    from shared.errors import ConfigError

    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise ConfigError(f"--stages names no stage; e.g. --stages {','.join(DEFAULT_STAGES)}")
    return names


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.stage_loop import run_stages
    from shared.stages.registry import build_stage

    return run_stages(PROCESS, [(name, build_stage(name, tree)) for name in stage_names(args.stages)], tree)
