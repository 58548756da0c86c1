"""Noticing that an input went silent, and saying so on the bus.

A control stage that keeps acting on the last ``robot/state`` after the robot
stopped reporting, or on a receiver that mocap stopped tracking, acts on a world
that may no longer be there. The watchdog keeps, per watched message type, when
the last valid and fresh message arrived (told by the node's receive callback,
:meth:`Node.on_arrival`, so it sees arrivals even while the service loop is busy or
idle). An input that was seen and
then stays silent for longer than ``safety.input_stale_s`` is *stale*: the service
holds (asks :meth:`InputWatchdog.stale`) and the watchdog announces
``event/input_stale`` once, with the input and the service; when the input comes
back it announces ``event/input_resumed``. Inputs never seen yet are not stale:
the services already wait for their first message.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import zenoh

from shared.contract import Event, Message
from shared.errors import ConfigError

STALE, RESUMED = "input_stale", "input_resumed"


@dataclass(frozen=True)
class SafetyConfig:
    """``safety.*``: how long an input may be silent before the services hold."""

    input_stale_s: float = 1.0

    def __post_init__(self) -> None:
        if not 0.05 <= self.input_stale_s <= 10.0:
            raise ConfigError(f"safety.input_stale_s={self.input_stale_s} must be within [0.05, 10] s")


class InputWatchdog:
    """Watches ``inputs`` of an open node until the node stops; the node must subscribe to
    them (``Node.subscribe``): their arrivals are what it hears of."""

    def __init__(self, node, inputs: Sequence[type[Message]], config: SafetyConfig) -> None:
        self._node = node
        self._stale_after_s = config.input_stale_s
        self._lock = threading.Lock()
        self._last_s: dict[type[Message], float] = {}
        self._stale: dict[type[Message], float] = {}  # stale input -> its last arrival
        self._announce = {kind: node.publisher(Event, kind) for kind in (STALE, RESUMED)}
        for message_type in inputs:
            node.on_arrival(message_type, lambda t=message_type: self._arrived(t))
        self._thread = threading.Thread(target=self._watch, name=f"{node.service}-watchdog", daemon=True)
        self._thread.start()

    def stale(self, message_type: type[Message]) -> bool:
        """True while ``message_type`` has been silent for longer than the bound."""
        with self._lock:
            last_s = self._last_s.get(message_type)
        return last_s is not None and time.monotonic() - last_s > self._stale_after_s

    def _arrived(self, message_type: type[Message]) -> None:
        with self._lock:
            self._last_s[message_type] = time.monotonic()

    def _watch(self) -> None:
        period_s = self._stale_after_s / 5
        while not self._node.stop.wait(period_s):
            with self._lock:
                watched = dict(self._last_s)
            now_s = time.monotonic()
            for message_type, last_s in watched.items():
                is_stale = now_s - last_s > self._stale_after_s
                if is_stale == (message_type in self._stale):
                    continue
                if is_stale:
                    self._stale[message_type] = last_s
                    silent_s = now_s - last_s
                else:  # how long it was gone: from its last message before to its first after
                    silent_s = last_s - self._stale.pop(message_type)
                kind = STALE if is_stale else RESUMED
                self._node.counters.add(kind)
                try:
                    self._announce[kind].put(Event(kind=kind, detail={
                        "input": message_type.TOPIC, "service": self._node.service,
                        "silent_s": round(silent_s, 3), "bound_s": self._stale_after_s}))
                except zenoh.ZError:
                    return
