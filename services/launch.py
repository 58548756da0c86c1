"""Starting one service: ``python -m services.<name>`` and ``handover run <name>`` share this path.

It sits between the services and the ``handover`` command: it imports the
service registry and the library, never ``services.cli``, so each
``services/<name>/__main__.py`` can use it without loading the command line.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from types import ModuleType

import zenoh

from services import service_module
from shared.config import add_config_args, config_from_args
from shared.errors import HandoverError
from shared.runtime import configure_logging

EXIT_ERROR = 2


def guarded(handler: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    """Run a command; project errors become one clear line on stderr and exit code 2."""
    try:
        return handler(args)
    except HandoverError as error:
        print(f"handover: error: {error}", file=sys.stderr)
    except zenoh.ZError as error:
        print(f"handover: zenoh error: {error}", file=sys.stderr)
    except KeyboardInterrupt:
        return 130
    return EXIT_ERROR


def add_service_parser(parser: argparse.ArgumentParser, module: ModuleType) -> None:
    """Common flags (config, connect, cell, log level) plus the service's own."""
    add_config_args(parser)
    parser.add_argument("--log-level", default="INFO", help="DEBUG, INFO, WARNING, ERROR")
    module.add_arguments(parser)
    parser.set_defaults(service_module=module)


def run_service(args: argparse.Namespace) -> int:
    configure_logging(args.log_level)
    return args.service_module.run(config_from_args(args), args)


def service_main(name: str, argv: list[str] | None = None) -> int:
    """Entry of ``python -m services.<name>``."""
    module = service_module(name)
    parser = argparse.ArgumentParser(prog=f"python -m services.{name}", description=module.HELP)
    add_service_parser(parser, module)
    return guarded(run_service, parser.parse_args(argv))
