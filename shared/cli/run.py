"""``handover run SERVICE`` and ``python -m services.SERVICE``: one code path for both."""

from __future__ import annotations

import argparse
import importlib
from types import ModuleType

from services import SERVICE_NAMES
from shared.config import add_config_args, config_from_args
from shared.runtime import configure_logging


def service_modules() -> dict[str, ModuleType]:
    """Every service package by name (light imports: heavy ones happen in ``run``)."""
    return {name: importlib.import_module(f"services.{name}") for name in SERVICE_NAMES}


def add_service_parser(parser: argparse.ArgumentParser, module: ModuleType) -> None:
    """Common flags (config, connect, cell, log level) plus the service's own."""
    add_config_args(parser)
    parser.add_argument("--log-level", default="INFO", help="DEBUG, INFO, WARNING, ERROR")
    module.add_arguments(parser)
    parser.set_defaults(service_module=module)


def add_run_command(subparsers: argparse._SubParsersAction) -> None:
    run = subparsers.add_parser("run", help="run one service in the foreground")
    services = run.add_subparsers(dest="service", required=True, metavar="SERVICE")
    for name, module in service_modules().items():
        add_service_parser(services.add_parser(name, help=module.HELP, description=module.HELP), module)
    run.set_defaults(handler=run_service)


def run_service(args: argparse.Namespace) -> int:
    configure_logging(args.log_level)
    return args.service_module.run(config_from_args(args), args)


def service_main(name: str, argv: list[str] | None = None) -> int:
    """Entry of ``python -m services.<name>``."""
    module = importlib.import_module(f"services.{name}")
    parser = argparse.ArgumentParser(prog=f"python -m services.{name}", description=module.HELP)
    add_service_parser(parser, module)
    args = parser.parse_args(argv)
    from shared.cli.app import guarded

    return guarded(run_service, args)
