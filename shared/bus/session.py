"""Opening Zenoh sessions from ``config/zenoh/*.json5`` plus overrides.

Sessions must be opened in the process that uses them, after any spawn:
Zenoh sessions do not survive ``fork()``.
"""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Iterable, MutableMapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import zenoh

from shared.bus.credentials import read_credentials
from shared.config import REPO_ROOT, build
from shared.contract import check_name
from shared.errors import ConfigError

LOG = logging.getLogger(__name__)

ZENOH_RUNTIMES = {
    "one-thread": "(rx: (handover: app), acc: (handover: app), tx: (handover: app), net: (handover: app), "
                  "app: (worker_threads: 1))",
    "zenoh-default": None,
}
"""``bus.zenoh_runtime``: the threads a process's Zenoh runs on (its ``ZENOH_RUNTIME``).
Zenoh's default is six worker threads per process (receive 2, transmit, accept, network,
application); every sample handed between them is a thread wake-up, and on a small machine
holding a dozen such processes those wake-ups cost more than the samples. ``one-thread``
runs all of them on one: each process's CPU and the pipeline's latency drop (measured in
docs/latency.md). A ``ZENOH_RUNTIME`` already in the environment is left as it is."""


@dataclass(frozen=True)
class BusConfig:
    """How a service reaches the bus and how it treats what arrives."""

    cell: str = "cell0"
    connect: tuple[str, ...] = ("tcp/127.0.0.1:7447",)
    zenoh_config: str = "zenoh/service.json5"
    config_dir: str = str(REPO_ROOT / "config")
    connect_wait_s: float = 30.0
    stats_period_s: float = 1.0
    max_age_s: float = 1.0
    inbox_depth: int = 64
    credentials: str | None = None  # user:password file for a secured router (credentials.py)
    zenoh_runtime: str = "one-thread"  # a key of ZENOH_RUNTIMES

    def __post_init__(self) -> None:
        try:
            check_name("cell", self.cell)
        except Exception as error:
            raise ConfigError(str(error)) from None
        if self.zenoh_runtime not in ZENOH_RUNTIMES:
            raise ConfigError(f"bus.zenoh_runtime must be one of {', '.join(ZENOH_RUNTIMES)}, got {self.zenoh_runtime!r}")
        if (
            self.stats_period_s <= 0
            or self.max_age_s < 0
            or self.inbox_depth < 1
            or self.connect_wait_s < 0
        ):
            raise ConfigError(
                "bus: stats_period_s must be > 0, max_age_s >= 0 (0 disables), "
                "inbox_depth >= 1, connect_wait_s >= 0"
            )

    @classmethod
    def from_tree(cls, tree: dict[str, Any]) -> BusConfig:
        """Build from the merged configuration tree (``cell`` + ``bus`` section)."""
        raw = dict(tree.get("bus") or {})
        raw.setdefault("cell", tree.get("cell", cls.cell))
        raw.setdefault("config_dir", tree.get("config_dir", cls.config_dir))
        return build(cls, raw, where="bus")


def use_zenoh_runtime(name: str, env: MutableMapping[str, str] = os.environ) -> None:
    """Choose the Zenoh threads (``ZENOH_RUNTIMES``) of this process, before its first
    session (Zenoh reads ``ZENOH_RUNTIME`` once, when it first starts its runtimes), or of a
    process to be started with ``env``."""
    spec = ZENOH_RUNTIMES[name]
    if spec is not None:
        env.setdefault("ZENOH_RUNTIME", spec)


def zenoh_config(file: str | Path, config_dir: str | Path, **overrides: Any) -> zenoh.Config:
    """Read a json5 Zenoh configuration and apply ``path=value`` overrides (``/`` as ``__``)."""
    path = Path(file)
    if not path.is_absolute():
        path = Path(config_dir) / path
    if not path.is_file():
        raise ConfigError(f"Zenoh configuration {path} not found")
    try:
        config = zenoh.Config.from_file(str(path))
        for key, value in overrides.items():
            config.insert_json5(key.replace("__", "/"), json.dumps(value))
    except zenoh.ZError as error:
        raise ConfigError(f"invalid Zenoh configuration {path}: {error}") from None
    return config


def open_client_session(config: BusConfig, *, wait_s: float = 0.0) -> zenoh.Session:
    """A client session connected to the configured router endpoint(s).

    Services pass ``wait_s`` (``bus.connect_wait_s``) so a cell can start in any
    order; tools fail at once so a person sees the problem immediately.
    """
    for endpoint in config.connect:
        _check_endpoint(endpoint)
    identity = None if config.credentials is None else read_credentials(config.credentials)
    use_zenoh_runtime(config.zenoh_runtime)
    deadline = time.monotonic() + wait_s
    while True:
        zconfig = zenoh_config(
            config.zenoh_config, config.config_dir, connect__endpoints=list(config.connect)
        )
        if identity is not None:
            _as_client(zconfig)
            identity.apply(zconfig)
        try:
            return zenoh.open(zconfig)
        except zenoh.ZError as error:
            if time.monotonic() >= deadline:
                raise ConfigError(
                    f"cannot reach the Zenoh router at {', '.join(config.connect)}: "
                    f"{str(error).split(' at ')[0]}; is `handover run router` running"
                    + ("?" if identity is None else f", and does it know the identity {identity.user!r}?")
                ) from None
            LOG.info("waiting for the router at %s", ", ".join(config.connect))
            time.sleep(0.5)


def _as_client(zconfig: zenoh.Config) -> None:
    """A login is for a secured router, whose access control sees only what passes through
    it: a peer would link to the other services directly, past it. So a session with
    credentials is a client of the router whatever mode its file names."""
    zconfig.insert_json5("mode", '"client"')
    zconfig.insert_json5("listen/endpoints", "[]")


def _check_endpoint(endpoint: str) -> None:
    protocol, separator, address = endpoint.partition("/")
    if not separator or protocol not in {"tcp", "udp", "tls", "quic", "ws", "unixsock-stream"} or not address:
        raise ConfigError(f"invalid endpoint {endpoint!r}; expected e.g. tcp/127.0.0.1:7447")


class KeyPublishers:
    """One Zenoh publisher per key, declared before anything is sent, for the tools that
    publish (``pub``, ``replay``, the live check): they can then wait for someone to listen.

    A session learns of the subscribers it can reach only some time after it opens (more
    than a second on a loaded machine), and what it puts before then goes nowhere: a tool
    that opened a session and sent at once lost its first message. A running cell's
    subscribers match at once, so the wait costs nothing there.
    """

    def __init__(self, session: zenoh.Session, keys: Iterable[str]) -> None:
        self._by_key = {key: session.declare_publisher(key) for key in dict.fromkeys(keys)}

    @property
    def keys(self) -> list[str]:
        return list(self._by_key)

    def put(self, key: str, data: bytes) -> None:
        self._by_key[key].put(data)

    def await_subscribers(self, timeout_s: float) -> bool:
        """True once some key has a matching subscriber (at once without keys); False after
        ``timeout_s``."""
        deadline = time.monotonic() + timeout_s
        while self._by_key and not any(p.matching_status.matching for p in self._by_key.values()):
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True
