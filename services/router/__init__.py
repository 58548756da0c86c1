"""The cell's Zenoh router: every service connects to it."""

from __future__ import annotations

import argparse
import logging
import threading
from dataclasses import dataclass
from typing import Any

HELP = "the cell's Zenoh router (every service connects to it)"
LOG = logging.getLogger("handover.router")


@dataclass(frozen=True)
class RouterConfig:
    """Where the router listens and which Zenoh file configures it (access control goes there)."""

    listen: str = "tcp/127.0.0.1:7447"
    zenoh_config: str = "zenoh/router.json5"
    mesh: tuple[str, ...] = ()  # other routers to link with: one router per host (docs/topology.md)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--listen", default=None, metavar="ENDPOINT", help="default: router.listen in config")
    parser.add_argument("--mesh", action="append", default=None, metavar="ENDPOINT",
                        help="another router to link with (repeatable; default: router.mesh in config)")


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    import zenoh

    from shared.bus import BusConfig, zenoh_config
    from shared.config import section
    from shared.contract import alive_key
    from shared.runtime import stop_on_signals

    config = section(tree, "router", RouterConfig)
    bus = BusConfig.from_tree(tree)
    listen = args.listen or config.listen
    stop = threading.Event()
    stop_on_signals(stop)
    mesh = list(args.mesh if args.mesh is not None else config.mesh)
    overrides: dict[str, Any] = {"listen__endpoints": [listen]}
    if mesh:
        overrides["connect__endpoints"] = mesh
    session = zenoh.open(zenoh_config(config.zenoh_config, bus.config_dir, **overrides))
    token = session.liveliness().declare_token(alive_key(bus.cell, "router"))
    LOG.info("router listening on %s (cell %s)%s", listen, bus.cell, f", linked to {', '.join(mesh)}" if mesh else "")
    try:
        stop.wait()
    finally:
        token.undeclare()
        session.close()
    return 0
