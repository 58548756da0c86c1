"""The ``handover`` command: one entry point, ``--help`` everywhere.

With ``--json`` a command writes exactly one JSON object to stdout; logs
always go to stderr. Subcommands live in modules of their own and import
nothing from here (their shared output helper is ``services.cli.output``).
"""

from __future__ import annotations

import argparse

from services.cli import bus_tools, check_tools, learning_tools, recording_tools, run, secrets_tool, study
from services.cli.demo import command as demo
from services.launch import guarded


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="handover",
        description="Human-like bimanual robot-to-human handovers over Zenoh.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run.add_run_command(subparsers)
    bus_tools.add_commands(subparsers)
    recording_tools.add_commands(subparsers)
    check_tools.add_commands(subparsers)
    learning_tools.add_commands(subparsers)
    demo.add_command(subparsers)
    study.add_commands(subparsers)
    secrets_tool.add_commands(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return guarded(args.handler, args)
