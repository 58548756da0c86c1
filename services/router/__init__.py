"""The cell's Zenoh router: every service connects to it.

Open by default (the loopback demo and tests). With ``--users FILE``
(``router.users_file``) it is secured: only identities in that dictionary may
connect and ``router.secured_zenoh_config``'s access control says what each may
publish (docs/security.md).
"""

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
    """Where the router listens and which Zenoh file configures it.

    ``users_file`` (a ``user:password`` dictionary from ``handover secrets``) secures
    the router: the Zenoh file is then ``secured_zenoh_config``, whose access control
    says what each user may publish.
    """

    listen: str = "tcp/127.0.0.1:7447"
    zenoh_config: str = "zenoh/router.json5"
    mesh: tuple[str, ...] = ()  # other routers to link with: one router per host (docs/topology.md)
    users_file: str | None = None
    secured_zenoh_config: str = "zenoh/router-secured.json5"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--listen", default=None, metavar="ENDPOINT", help="default: router.listen in config")
    parser.add_argument("--mesh", action="append", default=None, metavar="ENDPOINT",
                        help="another router to link with (repeatable; default: router.mesh in config)")
    parser.add_argument("--users", default=None, metavar="FILE",
                        help="secure the router with this user:password dictionary (router.users_file)")


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    import zenoh

    from shared.bus import BusConfig
    from shared.bus.session import use_zenoh_runtime
    from shared.config import section
    from shared.contract import alive_key
    from shared.runtime import stop_on_signals

    config = section(tree, "router", RouterConfig)
    bus = BusConfig.from_tree(tree)
    listen = args.listen or config.listen
    users_file = args.users or config.users_file
    stop = threading.Event()
    stop_on_signals(stop)
    mesh = list(args.mesh if args.mesh is not None else config.mesh)
    use_zenoh_runtime(bus.zenoh_runtime)
    session = zenoh.open(_zenoh_config(config, bus.config_dir, listen, users_file, mesh))
    token = session.liveliness().declare_token(alive_key(bus.cell, "router"))
    linked = f", linked to {', '.join(mesh)}" if mesh else ""
    if users_file is None:
        LOG.warning("router listening on %s (cell %s%s) is OPEN: no login, no access control; any "
                    "process that reaches it may command the robot (--users secures it, "
                    "docs/security.md)", listen, bus.cell, linked)
    else:
        LOG.info("router listening on %s (cell %s%s), secured: identities from %s, access control "
                 "from %s", listen, bus.cell, linked, users_file, config.secured_zenoh_config)
    try:
        stop.wait()
    finally:
        token.undeclare()
        session.close()
    return 0


def _zenoh_config(config: RouterConfig, config_dir: str, listen: str, users_file: str | None,
                 mesh: list[str] | None = None):
    """The open router's Zenoh configuration, or the secured one logging in from ``users_file``;
    linked to the ``mesh`` routers when given."""
    from pathlib import Path

    from shared.bus import zenoh_config
    from shared.errors import ConfigError

    endpoints: dict[str, Any] = {"listen__endpoints": [listen]}
    if mesh:
        endpoints["connect__endpoints"] = mesh
    if users_file is None:
        return zenoh_config(config.zenoh_config, config_dir, **endpoints)
    if not Path(users_file).is_file():
        raise ConfigError(f"router users file {users_file} not found (make it with `handover secrets`)")
    secured = zenoh_config(config.secured_zenoh_config, config_dir, **endpoints,
                           transport__auth__usrpwd__dictionary_file=str(Path(users_file).resolve()))
    if secured.get_json("access_control/enabled") != "true":
        raise ConfigError(f"{config.secured_zenoh_config} must enable access_control: a login "
                          "without it lets every identity publish everything")
    return secured
