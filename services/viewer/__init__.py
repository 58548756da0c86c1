"""viewer: the cell as a live 3-D web page, from the bus like any other observer.

Subscribes to the cell's state, receiver, plans and events and draws the newest of
each at ``viewer.update_hz`` (a browser needs no more than that, and the cell's 50 Hz
would only queue up in the page); events and the service table are shown as they
come. A lenient observer: it never publishes on the cell's keys, and whatever it
cannot use is counted and skipped.
"""

from __future__ import annotations

import argparse
import logging
import threading
import time
from dataclasses import dataclass, replace
from typing import Any

from shared.errors import ConfigError

HELP = "live 3-D view of the cell in a web browser (viser): arms, object, receiver, plans, phase, services"
LOG = logging.getLogger("handover.viewer")


@dataclass(frozen=True)
class ViewerConfig:
    """``host`` 127.0.0.1 keeps the page on this machine; 0.0.0.0 shows it to the network."""

    host: str = "127.0.0.1"
    port: int = 8080
    update_hz: float = 25.0

    def __post_init__(self) -> None:
        if not 1 <= self.port <= 65535:
            raise ConfigError(f"viewer.port={self.port} must be within 1..65535")
        if not 1.0 <= self.update_hz <= 60.0:
            raise ConfigError(f"viewer.update_hz={self.update_hz} must be within [1, 60]")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=None, help="HTTP port of the page (default viewer.port, 8080)")
    parser.add_argument("--host", default=None,
                        help="address to serve on (default viewer.host, 127.0.0.1: this machine only)")


class _Liveliness:
    """Names of the services whose ``alive/<service>`` token is up, kept by a Zenoh callback."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._alive: set[str] = set()

    def on_sample(self, sample) -> None:
        import zenoh

        name = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            (self._alive.add if sample.kind == zenoh.SampleKind.PUT else self._alive.discard)(name)

    def names(self) -> set[str]:
        with self._lock:
            return set(self._alive)


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    import viser

    from shared.config import section
    from shared.contract import Event, GripPlan, HandsPlan, ReceiverHands, RobotState, ServiceStats
    from shared.contract.keys import ALIVE, ROOT
    from shared.robot import MountConfig
    from shared.runtime import service_node
    from shared.viewer import CellPresenter, CellView, StatusPanel

    config = section(tree, "viewer", ViewerConfig)
    config = replace(config, **{k: v for k, v in (("host", args.host), ("port", args.port)) if v is not None})
    server = viser.ViserServer(host=config.host, port=config.port, label="handover", verbose=False)
    try:
        presenter = CellPresenter(CellView(server, section(tree, "robot", MountConfig)), StatusPanel(server))
        LOG.info("viewer on http://%s:%d", config.host, server.get_port())
        alive = _Liveliness()
        with service_node("viewer", tree) as node:
            for message_type in (RobotState, ReceiverHands, HandsPlan, GripPlan, ServiceStats, Event):
                node.subscribe(message_type)
            tokens = node.session.liveliness().declare_subscriber(
                f"{ROOT}/{node.config.cell}/{ALIVE}/*", alive.on_sample, history=True)
            period_s = 1.0 / config.update_hz
            next_draw_s = next_table_s = time.monotonic()
            try:
                while not node.stop.is_set():
                    for message in node.messages(until_s=next_draw_s):
                        if (problem := presenter.take(message)) is not None:
                            node.report_invalid(type(message).__name__, problem)
                    presenter.draw()
                    next_draw_s += period_s
                    if next_draw_s < time.monotonic():  # drawing fell behind: skip, do not bunch up
                        next_draw_s = time.monotonic() + period_s
                    if time.monotonic() >= next_table_s:
                        presenter.show_services(alive.names())
                        next_table_s = time.monotonic() + 1.0
            finally:
                tokens.undeclare()
    finally:
        server.stop()
    return 0
