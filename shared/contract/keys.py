"""The key space: ``handover/<cell>/<topic>[/<suffix>]``.

Several robot cells share one Zenoh network by using different cell names.
"""

from __future__ import annotations

import re

from shared.contract.messages import MESSAGE_TYPES, Message
from shared.errors import ContractError

ROOT = "handover"
ALIVE = "alive"
_NAME = re.compile(r"^[A-Za-z0-9_\-]{1,64}$")
_TOPICS = {message_type.TOPIC: message_type for message_type in MESSAGE_TYPES}


def check_name(kind: str, name: str) -> str:
    """Validate a cell or service name (one key chunk, no wildcards)."""
    if not _NAME.match(name):
        raise ContractError(
            f"invalid {kind} name {name!r}: use 1-64 letters, digits, '_' or '-'"
        )
    return name


def topic_key(cell: str, message_type: type[Message], suffix: str | None = None) -> str:
    """The full key a message type is published on; ``suffix`` fills a trailing ``*``."""
    check_name("cell", cell)
    topic = message_type.TOPIC
    if topic.endswith("/*"):
        if suffix is None:
            raise ContractError(f"topic '{topic}' needs a suffix (e.g. the service name)")
        topic = topic[:-1] + check_name("key suffix", suffix)
    elif suffix is not None:
        raise ContractError(f"topic '{topic}' takes no suffix")
    return f"{ROOT}/{cell}/{topic}"


def alive_key(cell: str, service: str) -> str:
    """Liveliness token key of one service."""
    return f"{ROOT}/{check_name('cell', cell)}/{ALIVE}/{check_name('service', service)}"


def message_type_for_key(key: str) -> type[Message]:
    """The message type carried on a concrete key, or ContractError listing the valid topics."""
    parts = key.split("/")
    if len(parts) < 3 or parts[0] != ROOT:
        raise ContractError(f"key {key!r} is not under '{ROOT}/<cell>/'")
    topic = "/".join(parts[2:])
    if topic in _TOPICS:
        return _TOPICS[topic]
    if len(parts) == 4 and f"{parts[2]}/*" in _TOPICS:
        return _TOPICS[f"{parts[2]}/*"]
    raise ContractError(
        f"key {key!r} carries no known topic; known: {', '.join(sorted(_TOPICS))}"
    )
