"""Watching a running cell from outside, as any external tool would: decode and keep.

The monitor subscribes to the whole cell and keeps, per message type, the
receive time and the decoded message. A demo lasts minutes, so memory is not a
concern; losing a sample is, so nothing here is bounded or dropped.
"""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from dataclasses import dataclass, field

import zenoh

from shared.contract import Message, RobotCommand, ServiceStats, decode_for_key
from shared.errors import ContractError


@dataclass(frozen=True)
class Seen:
    """A message and when the monitor received it [s, wall clock]."""

    received_s: float
    message: Message


@dataclass
class Trace:
    """Everything the monitor saw, by message type name."""

    messages: dict[str, list[Seen]] = field(default_factory=lambda: defaultdict(list))
    latencies_s: list[float] = field(default_factory=list)
    stats: dict[str, dict[str, int]] = field(default_factory=dict)
    undecodable: int = 0

    def of(self, message_type: type[Message]) -> list[Seen]:
        return self.messages.get(message_type.__name__, [])


class CellMonitor:
    """Subscribes to ``handover/<cell>/**`` on an open session until closed."""

    def __init__(self, session: zenoh.Session, cell: str) -> None:
        self.trace = Trace()
        self._lock = threading.Lock()
        self._subscriber = session.declare_subscriber(f"handover/{cell}/**", self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        now_s = time.time()
        key = str(sample.key_expr)
        if "/alive/" in key:
            return
        try:
            message = decode_for_key(key, sample.payload.to_bytes())
        except ContractError:
            with self._lock:
                self.trace.undecodable += 1
            return
        with self._lock:
            if isinstance(message, ServiceStats):
                self.trace.stats[message.service] = message.counters
                return
            self.trace.messages[type(message).__name__].append(Seen(now_s, message))
            if isinstance(message, RobotCommand):
                self.trace.latencies_s.append(now_s - message.origin)

    def count(self, message_type: type[Message]) -> int:
        """How many messages of ``message_type`` have been seen so far."""
        with self._lock:
            return len(self.trace.of(message_type))

    def close(self) -> None:
        self._subscriber.undeclare()
