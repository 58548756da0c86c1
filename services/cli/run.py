"""``handover run SERVICE``: the same code path as ``python -m services.SERVICE``."""

from __future__ import annotations

import argparse

from services import SERVICE_NAMES, service_module
from services.launch import add_service_parser, run_service


def add_run_command(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("run", help="run one service in the foreground")
    services = run.add_subparsers(dest="service", required=True, metavar="SERVICE")
    for name in SERVICE_NAMES:
        module = service_module(name)
        add_service_parser(services.add_parser(name, help=module.HELP, description=module.HELP), module)
    run.set_defaults(handler=run_service)
