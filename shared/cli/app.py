"""The ``handover`` command: one entry point, ``--help`` everywhere.

With ``--json`` a command writes exactly one JSON object to stdout; logs
always go to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from typing import Any

from shared.errors import HandoverError

EXIT_ERROR = 2


def build_parser() -> argparse.ArgumentParser:
    from shared.cli import bus_tools, demo, learning_tools, recording_tools, run, study

    parser = argparse.ArgumentParser(
        prog="handover",
        description="Human-like bimanual robot-to-human handovers over Zenoh.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run.add_run_command(subparsers)
    bus_tools.add_commands(subparsers)
    recording_tools.add_commands(subparsers)
    learning_tools.add_commands(subparsers)
    demo.add_command(subparsers)
    study.add_commands(subparsers)
    return parser


def json_line(value: Any) -> str:
    """Strict JSON for ``--json`` output: NaN and infinities (undefined metrics) become null."""

    def finite(item: Any) -> Any:
        if isinstance(item, float) and not math.isfinite(item):
            return None
        if isinstance(item, dict):
            return {key: finite(entry) for key, entry in item.items()}
        if isinstance(item, (list, tuple)):
            return [finite(entry) for entry in item]
        return item

    return json.dumps(finite(value), allow_nan=False, default=str)


def guarded(handler: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run a command; project errors become one clear line on stderr and exit code 2."""
    import zenoh

    try:
        return handler(args)
    except HandoverError as error:
        print(f"handover: error: {error}", file=sys.stderr)
    except zenoh.ZError as error:
        print(f"handover: zenoh error: {error}", file=sys.stderr)
    except KeyboardInterrupt:
        return 130
    return EXIT_ERROR


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return guarded(args.handler, args)
