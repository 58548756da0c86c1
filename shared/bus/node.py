"""A service's presence on the bus: publishers, one inbox, liveliness, counters.

Everything a service subscribes to lands, already decoded and validated, in
one bounded inbox, so the service loop stays boring: take the next message,
branch on its type, publish. Invalid messages are counted, logged once per
kind and dropped; so are messages older than ``max_age_s``. When the inbox is
full the oldest periodic entry is dropped and counted as stale (a control loop
wants the newest data, not a backlog); events are kept.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, fields
from typing import TypeVar

import zenoh

from shared.bus.session import BusConfig, open_client_session
from shared.contract import (
    Event,
    Message,
    ServiceStats,
    alive_key,
    check_name,
    decode,
    encode,
    topic_key,
)
from shared.contract.fields import MAX_TRACE_STAGES, STAGE_NAME_CHARS
from shared.errors import ContractError

LOG = logging.getLogger(__name__)
M = TypeVar("M", bound=Message)


class Counters:
    """Thread-safe named counters (Zenoh callbacks run on Zenoh's threads)."""

    STANDARD = ("received", "published", "dropped_invalid", "dropped_stale")

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._values = dict.fromkeys(self.STANDARD, 0)

    def add(self, name: str, amount: int = 1) -> None:
        with self._lock:
            self._values[name] = self._values.get(name, 0) + amount

    def set(self, name: str, value: int) -> None:
        """Mirror a count kept elsewhere (e.g. a mocap client's own counters)."""
        with self._lock:
            self._values[name] = value

    def snapshot(self) -> dict[str, int]:
        with self._lock:
            return dict(self._values)


@dataclass(frozen=True)
class Received:
    """One inbox entry: the key it came on and the validated message."""

    key: str
    message: Message


_RECEIVED_S = "_bus_received_s"  # set on each decoded message, never on the wire


def received_s(message: Message) -> float | None:
    """When this node decoded ``message`` (wall clock [s]); None for messages built here."""
    return getattr(message, _RECEIVED_S, None)


def handed_over(message: M) -> M:
    """``message`` (as published here) received now by a stage in the same process: the
    time a stage hosted beside its producer takes it in (``services.chain``), so its trace
    row spans its own step as a row of a stage in a process of its own would."""
    object.__setattr__(message, _RECEIVED_S, time.time())
    return message


_STAMP_SPECS = {f.name: f.metadata["spec"] for f in fields(Message) if f.name in ("seq", "stamp", "origin", "trace")}


def _stamped(message: M, **stamps: object) -> M:
    """``message`` with the fields a publisher sets, each checked by its own field spec.

    ``dataclasses.replace`` would re-check every field (~25 µs for a command, paid per
    message by every stage); the others were checked when ``message`` was built and a
    frozen record cannot have changed since, so checking only what changes keeps every check."""
    stamped = object.__new__(type(message))  # a frozen record's copy, as copy.copy makes it, at a third of its cost
    values = vars(stamped)
    values.update(vars(message))
    values.pop(_RECEIVED_S, None)  # built here, not received
    for name, value in stamps.items():
        values[name] = _STAMP_SPECS[name].check(name, value)
    return stamped


class Publisher:
    """Publishes one message type, filling ``v``, ``seq``, ``stamp``, ``origin`` and ``trace``."""

    def __init__(self, publisher: zenoh.Publisher, counters: Counters | None, stage: str = "") -> None:
        self._publisher = publisher
        self._counters = counters
        self._stage = stage[:STAGE_NAME_CHARS]
        self._seq = 0

    def put(self, message: M, *, origin: float | None = None, cause: Message | None = None) -> M:
        """Stamp and send; ``origin`` defaults to the new stamp (a source message).

        ``cause``: the received message this one is computed from. Its ``origin`` is
        carried on and its ``trace`` extended by this stage's receive and publish times.
        """
        stamp = time.time()
        trace = message.trace
        if cause is not None:
            origin = cause.origin
            received = received_s(cause)
            row = (self._stage, stamp if received is None else received, stamp)
            trace = ((*(cause.trace or ()), row))[-MAX_TRACE_STAGES:]
        stamped = _stamped(message, seq=self._seq, stamp=stamp, origin=stamp if origin is None else origin, trace=trace)
        self._publisher.put(encode(stamped))
        self._seq += 1
        if self._counters is not None:
            self._counters.add("published")
        return stamped

    def undeclare(self) -> None:
        self._publisher.undeclare()


class Node:
    """Open with ``with Node(service, config) as node:``; closes cleanly on exit."""

    def __init__(self, service: str, config: BusConfig) -> None:
        self.service = check_name("service", service)
        self.config = config
        self.counters = Counters()
        self.stop = threading.Event()
        self._inbox: collections.deque[Received] = collections.deque()
        self._inbox_ready = threading.Condition()
        self._logged_kinds: set[str] = set()
        self._session: zenoh.Session | None = None
        self._declared: list = []
        self._publishers: list[Publisher] = []
        self._stats_thread: threading.Thread | None = None
        self._arrival_listeners: dict[type[Message], list[Callable[[], None]]] = {}
        self._services: dict[str, tuple[Counters, Publisher]] = {}  # this service and those it hosts -> counters, stats

    def __enter__(self) -> Node:
        self._session = open_client_session(self.config, wait_s=self.config.connect_wait_s)
        self._announce(self.service, self.counters)
        self._stats_thread = threading.Thread(target=self._publish_stats, name=f"{self.service}-stats", daemon=True)
        self._stats_thread.start()
        return self

    def host(self, service: str) -> Counters:
        """Announce another service that runs in this process (``services.chain``): its
        liveliness token, and ``stats/<service>`` from counters of its own (returned), so
        tools see each hosted service as they would see it in a process of its own."""
        service = check_name("service", service)
        if service in self._services:
            raise ValueError(f"service {service!r} is already on this node")
        counters = Counters()
        self._announce(service, counters)
        return counters

    def _announce(self, service: str, counters: Counters) -> None:
        self._declared.append(self.session.liveliness().declare_token(alive_key(self.config.cell, service)))
        stats = Publisher(  # not counted: the counters describe the service's own traffic
            self.session.declare_publisher(self.key(ServiceStats, service)), None
        )
        self._publishers.append(stats)
        self._services[service] = (counters, stats)

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def session(self) -> zenoh.Session:
        if self._session is None:
            raise RuntimeError("Node is not open; use `with Node(...) as node:`")
        return self._session

    def key(self, message_type: type[Message], suffix: str | None = None) -> str:
        return topic_key(self.config.cell, message_type, suffix)

    def publisher(self, message_type: type[Message], suffix: str | None = None, *,
                  service: str | None = None) -> Publisher:
        """A publisher on ``message_type``'s key; ``service``: a hosted service's (:meth:`host`),
        counted in its counters and named in the trace rows it adds."""
        service = self.service if service is None else service
        publisher = Publisher(
            self.session.declare_publisher(self.key(message_type, suffix)), self._services[service][0], service
        )
        self._publishers.append(publisher)
        return publisher

    def subscribe(self, message_type: type[Message], suffix: str = "*") -> None:
        """Deliver validated messages of ``message_type`` into the inbox."""
        keyexpr = self.key(message_type, suffix) if message_type.TOPIC.endswith("/*") and suffix != "*" else (
            self.key(message_type, "x")[:-1] + "*" if message_type.TOPIC.endswith("/*") else self.key(message_type)
        )  # suffix "*": every suffix (the name check refuses a wildcard)
        self._declared.append(
            self.session.declare_subscriber(
                keyexpr, lambda sample: self._on_sample(message_type, sample)
            )
        )

    def on_arrival(self, message_type: type[Message], listener: Callable[[], None]) -> None:
        """Call ``listener`` (on Zenoh's thread) for each valid, fresh ``message_type`` that
        :meth:`subscribe` delivers, whatever the service loop is doing. Why not a subscriber
        of the listener's own: on one session that is a second callback and a second decode
        of every sample (on a 2-core machine ~0.1 ms each), for a time of arrival."""
        self._arrival_listeners.setdefault(message_type, []).append(listener)

    def declare_raw_subscriber(self, keyexpr: str, callback) -> None:
        """Undecoded samples for observers that keep bytes as they are (the recorder)."""
        self._declared.append(self.session.declare_subscriber(keyexpr, callback))

    def answer_queries(self, keyexpr: str, payload: bytes) -> None:
        """Reply ``payload`` to every query on ``keyexpr`` (a service's provenance)."""
        self._declared.append(
            self.session.declare_queryable(keyexpr, lambda query: query.reply(keyexpr, payload))
        )

    def messages(self, *, until_s: float | None = None, poll_s: float = 0.2) -> Iterator[Message]:
        """The service loop's input: validated messages, oldest first, until the node stops.

        With ``until_s`` (a ``time.monotonic()`` deadline) it also ends at that time,
        so a fixed-rate service can drain its inbox between ticks. What was queued by
        the deadline is still yielded after it (at most an inbox's worth): a tick that
        ran late would otherwise take in nothing, the inbox would fill, and the service
        would act on inputs ever older (a simulator 0.27 s behind its commands).
        """
        while not self.stop.is_set():
            timeout_s = poll_s if until_s is None else until_s - time.monotonic()
            if timeout_s <= 0:
                yield from self._queued()
                return
            received = self.receive(timeout_s)
            if received is not None:
                yield received.message

    def _queued(self) -> Iterator[Message]:
        """The messages in the inbox now, oldest first, without waiting for more."""
        with self._inbox_ready:
            waiting = len(self._inbox)
        for _ in range(waiting):
            received = self.receive(0.0)
            if received is None:
                return
            yield received.message

    def receive(self, timeout_s: float) -> Received | None:
        """The oldest inbox entry, waiting at most ``timeout_s``; None on timeout or stop."""
        deadline = time.monotonic() + timeout_s
        with self._inbox_ready:
            while not self._inbox:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or self.stop.is_set():
                    return None
                self._inbox_ready.wait(min(remaining, 0.1))
            return self._inbox.popleft()

    def report_invalid(self, kind: str, detail: str) -> None:
        """Count and log (once per kind) something this service refused."""
        self.counters.add("dropped_invalid")
        if kind not in self._logged_kinds:
            self._logged_kinds.add(kind)
            LOG.warning("%s: dropped %s (%s); further ones are only counted", self.service, kind, detail)

    def _on_sample(self, message_type: type[Message], sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        self.counters.add("received")
        now_s = time.time()
        try:
            message = decode(message_type, sample.payload.to_bytes())
        except ContractError as error:
            self.report_invalid(f"invalid {message_type.TOPIC}: {str(error).split(':')[0]}", str(error))
            return
        object.__setattr__(message, _RECEIVED_S, now_s)
        if self.config.max_age_s and time.time() - message.stamp > self.config.max_age_s:
            self.counters.add("dropped_stale")
            return
        for listener in self._arrival_listeners.get(message_type, ()):
            listener()
        with self._inbox_ready:
            if len(self._inbox) >= self.config.inbox_depth:
                self._drop_oldest_sample()
            self._inbox.append(Received(key, message))
            self._inbox_ready.notify()

    def _drop_oldest_sample(self) -> None:
        """Make room: the oldest periodic message goes, events stay (a missed
        ``handover_start`` would leave a service in the previous handover)."""
        for index, entry in enumerate(self._inbox):
            if not isinstance(entry.message, Event):
                del self._inbox[index]
                break
        else:
            self._inbox.popleft()
        self.counters.add("dropped_stale")

    def _publish_stats(self) -> None:
        while not self.stop.wait(self.config.stats_period_s):
            try:
                for service, (counters, stats) in list(self._services.items()):
                    stats.put(ServiceStats(service=service, counters=counters.snapshot()))
            except zenoh.ZError:
                return

    def close(self) -> None:
        """Undeclare everything and close the session; safe to call twice."""
        self.stop.set()
        if self._stats_thread is not None:
            self._stats_thread.join(timeout=2.0)
            self._stats_thread = None
        if self._session is None:
            return
        for declared in reversed(self._declared):
            declared.undeclare()
        for publisher in self._publishers:
            publisher.undeclare()
        self._declared.clear()
        self._publishers.clear()
        self._services.clear()
        self._session.close()
        self._session = None
