"""The recorder's side of provenance: ask each service that comes alive what it runs with."""

from __future__ import annotations

import logging
import queue
import threading
import time

import zenoh

from shared.contract.keys import ALIVE, ROOT
from shared.recording import McapLog
from shared.recording.provenance import SERVICE_METADATA_PREFIX, config_key

LOG = logging.getLogger("handover.recorder")
ATTEMPTS = 10
"""A service declares its liveliness token just before it answers queries: retry a little."""
RETRY_S = 0.5


class ProvenanceCollector:
    """Writes ``config/<service>`` metadata for every service seen alive in the cell.

    Queries run on a thread of their own, not in Zenoh's callback. A service that comes
    back with another configuration gets a second record (``config/<service>#2``).
    """

    def __init__(self, session: zenoh.Session, cell: str, log: McapLog) -> None:
        self._session, self._cell, self._log = session, cell, log
        self._pending: queue.Queue[str | None] = queue.Queue()
        self._written: dict[str, list[bytes]] = {}
        self._thread = threading.Thread(target=self._work, name="recorder-provenance", daemon=True)
        self._thread.start()
        self._watch = session.liveliness().declare_subscriber(
            f"{ROOT}/{cell}/{ALIVE}/*", self._on_token, history=True)

    def _on_token(self, sample: zenoh.Sample) -> None:
        if sample.kind == zenoh.SampleKind.PUT:
            self._pending.put(str(sample.key_expr).rsplit("/", 1)[-1])

    def _work(self) -> None:
        while (service := self._pending.get()) is not None:
            if service != "recorder":
                self._ask(service)

    def _ask(self, service: str) -> None:
        for _ in range(ATTEMPTS):
            for reply in self._session.get(config_key(self._cell, service), timeout=RETRY_S):
                if reply.ok is not None:
                    self._write(service, reply.ok.payload.to_bytes())
                    return
            time.sleep(RETRY_S)  # no queryable yet: a get without one returns at once
        LOG.warning("%s did not say what it runs with; the recording lacks its configuration", service)

    def _write(self, service: str, payload: bytes) -> None:
        seen = self._written.setdefault(service, [])
        if payload in seen:
            return
        seen.append(payload)
        name = SERVICE_METADATA_PREFIX + service + (f"#{len(seen)}" if len(seen) > 1 else "")
        self._log.write_metadata(name, {"json": payload.decode("utf-8", errors="replace")})
        LOG.info("recorded the configuration of %s", service)

    def close(self) -> None:
        self._watch.undeclare()
        self._pending.put(None)
        self._thread.join(timeout=2 * ATTEMPTS * RETRY_S)
