"""Process-level plumbing shared by every service: logging, stop signals, the node, the rate."""

from __future__ import annotations

import contextlib
import logging
import signal
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from shared.errors import ConfigError

if TYPE_CHECKING:
    from shared.bus import Counters, Node


def configure_logging(level: str = "INFO") -> None:
    """Logs go to stderr, so stdout stays free for ``--json`` output and echo lines."""
    logging.basicConfig(
        stream=sys.stderr,
        level=getattr(logging, level.upper(), logging.INFO),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )


def stop_on_signals(stop: threading.Event) -> None:
    """SIGINT and SIGTERM set ``stop``; the service loop notices and closes cleanly."""

    def handler(signum: int, _frame: object) -> None:
        logging.getLogger(__name__).info("received %s, stopping", signal.Signals(signum).name)
        stop.set()

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)


@contextlib.contextmanager
def service_node(service: str, tree: dict[str, Any]) -> Iterator[Node]:
    """Open a service's node from the configuration tree, stopping on SIGINT/SIGTERM."""
    from shared.bus import BusConfig, Node

    bus = BusConfig.from_tree(tree)
    with Node(service, bus) as node:
        stop_on_signals(node.stop)
        _answer_provenance(node, service, tree)
        logging.getLogger(f"handover.{service}").info(
            "%s up in cell %s via %s", service, bus.cell, ", ".join(bus.connect)
        )
        yield node


def host_service(node: Node, service: str, tree: dict[str, Any]) -> Counters:
    """Another service in ``node``'s process (``services.chain``): its liveliness token, its
    ``stats/<service>`` from the counters returned, and its provenance for the recorder."""
    counters = node.host(service)
    _answer_provenance(node, service, tree)
    logging.getLogger(f"handover.{node.service}").info("%s runs in this process", service)
    return counters


def _answer_provenance(node: Node, service: str, tree: dict[str, Any]) -> None:
    from shared.recording.provenance import Provenance, config_key

    node.answer_queries(config_key(node.config.cell, service), Provenance.of(service, tree).to_json().encode())


class Ticker:
    """Fixed-rate ticks on the monotonic clock.

    A tick due up to ``catch_up_s`` ago runs at once, so a loop held up for a moment (a
    busy core) catches up with the clock and skips nothing, as a mocap system still sends
    every frame when its host is busy. Further behind, the schedule re-anchors to now
    instead of bunching up further: the ticks in between are skipped and ``advance``
    says so. ``catch_up_s`` below one period is one period.
    """

    def __init__(self, period_s: float, catch_up_s: float = 0.0) -> None:
        self.period_s = period_s
        self.catch_up_s = max(period_s, catch_up_s)
        self.next_s = self.started_s = time.monotonic()
        self.ticks = 0
        self.behind = False  # the next tick is more than a period overdue: it runs at once, catching up

    @property
    def real_time_factor(self) -> float:
        """Ticks run over the ticks the wall clock has had room for since the start: 1.0
        when the loop keeps its rate, less when its work takes longer than a period (a
        simulator then runs slower than real time)."""
        elapsed_s = time.monotonic() - self.started_s
        return 1.0 if elapsed_s <= 0 else self.ticks * self.period_s / elapsed_s

    def advance(self) -> bool:
        """Schedule the next tick; True when the schedule re-anchored (ticks skipped)."""
        self.ticks += 1
        self.next_s += self.period_s
        now_s = time.monotonic()
        if now_s - self.next_s > self.catch_up_s:
            self.next_s = now_s
            self.behind = False
            return True
        self.behind = now_s - self.next_s > self.period_s
        return False

    def advance_counted(self, counters: Counters) -> None:
        """:meth:`advance`, counted in a service's ``counters``: ``overruns`` when ticks were
        skipped, ``late_ticks`` when the next one runs at once to catch up."""
        if self.advance():
            counters.add("overruns")
        elif self.behind:
            counters.add("late_ticks")


@dataclass(frozen=True)
class ControlConfig:
    """The control loop's rate, shared by mocap, planning, IK and the simulator."""

    rate_hz: float = 120.0
    catch_up_s: float = 0.02
    """How far behind the wall clock a source of ticks (the simulator, a mocap replay or
    synthetic receiver) may fall and still run every tick: ``Ticker.catch_up_s``."""

    def __post_init__(self) -> None:
        if not 1.0 <= self.rate_hz <= 1000.0:
            raise ConfigError(f"control.rate_hz={self.rate_hz} must be within [1, 1000]")
        if not 0.0 <= self.catch_up_s <= 1.0:
            raise ConfigError(f"control.catch_up_s={self.catch_up_s} must be within [0, 1] s")

    @property
    def period_s(self) -> float:
        return 1.0 / self.rate_hz
