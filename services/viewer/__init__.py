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
    from shared.viewer import CellView, ObjectShape, StatusPanel

    config = section(tree, "viewer", ViewerConfig)
    config = replace(config, **{k: v for k, v in (("host", args.host), ("port", args.port)) if v is not None})
    server = viser.ViserServer(host=config.host, port=config.port, label="handover", verbose=False)
    try:
        view, panel = CellView(server, section(tree, "robot", MountConfig)), StatusPanel(server)
        LOG.info("viewer on http://%s:%d", config.host, server.get_port())
        latest: dict[type, Any] = {}
        counters: dict[str, dict[str, int]] = {}
        alive = _Liveliness()
        with service_node("viewer", tree) as node:
            for message_type in (RobotState, ReceiverHands, HandsPlan, GripPlan, ServiceStats):
                node.subscribe(message_type)
            node.subscribe(Event)
            token_watch = node.session.liveliness().declare_subscriber(
                f"{ROOT}/{node.config.cell}/{ALIVE}/*", alive.on_sample, history=True)
            period_s, next_draw_s, next_table_s = 1.0 / config.update_hz, time.monotonic(), time.monotonic()
            try:
                while not node.stop.is_set():
                    for message in node.messages(until_s=next_draw_s):
                        match message:
                            case Event(kind=kind, detail=detail):
                                detail = detail or {}
                                if kind == "handover_start":
                                    if (shape := _object_shape(detail, ObjectShape)) is not None:
                                        view.show_object_shape(shape)
                                    else:
                                        node.report_invalid("handover_start sizes", f"no usable sizes in {detail}")
                                panel.show_event(kind, detail)
                            case ServiceStats(service=service, counters=values):
                                counters[service] = values
                            case _:
                                latest[type(message)] = message
                    _draw(view, panel, latest)
                    latest.clear()
                    next_draw_s += period_s
                    if time.monotonic() > next_draw_s:  # drawing fell behind: skip, do not bunch up
                        next_draw_s = time.monotonic() + period_s
                    if time.monotonic() >= next_table_s:
                        panel.show_services(alive.names(), counters)
                        next_table_s = time.monotonic() + 1.0
            finally:
                token_watch.undeclare()
    finally:
        server.stop()
    return 0


def _object_shape(detail: dict, shape_type):
    """The object's shape and size from a ``handover_start`` detail, or None if they are
    missing or not positive numbers (the viewer then keeps what it shows)."""
    try:
        size_m = tuple(float(detail[k]) for k in ("depth_m", "width_m", "height_m"))
    except (KeyError, TypeError, ValueError):
        return None
    if not all(0.0 < s < 5.0 for s in size_m):
        return None
    return shape_type(str(detail.get("shape", "box")), size_m)


def _draw(view, panel, latest: dict[type, Any]) -> None:
    """Move every scene node whose message arrived since the last draw."""
    from shared.contract import GripPlan, HandsPlan, ReceiverHands, RobotState
    from shared.mocap.figure import Stance

    if (state := latest.get(RobotState)) is not None:
        view.show_robot(state.q, state.gripper)
        view.show_object_pose(state.object.position, state.object.quat_wxyz)
    if (frame := latest.get(ReceiverHands)) is not None:
        view.show_receiver(frame.left, frame.right, Stance.reported(frame.height_m, frame.stand))
    if (plan := latest.get(HandsPlan)) is not None:
        view.show_plan(plan.left, plan.right)
        panel.show_phase(plan.phase, plan.controller)
    if (grip := latest.get(GripPlan)) is not None:
        view.show_grip(grip.left, grip.right)
