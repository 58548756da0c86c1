"""msgpack encoding and strict decoding of contract messages.

Decoding untrusted bytes raises only :class:`ContractError`: whatever the
bytes are, a service can count the message as invalid and carry on.
"""

from __future__ import annotations

from typing import Any, TypeVar

import msgpack
import msgspec

from shared.contract.keys import message_type_for_key
from shared.contract.messages import Message, check_version
from shared.contract.record import encoding_view
from shared.contract.typed import decode_typed
from shared.errors import ContractError

MAX_MESSAGE_BYTES = 1 << 20

M = TypeVar("M", bound=Message)


_ENCODER = msgspec.msgpack.Encoder()


def encode(message: Message) -> bytes:
    """msgpack bytes of a (already validated) message: the map ``to_wire`` makes, built and
    packed in C (``encoding_view``)."""
    return _ENCODER.encode(msgspec.convert(message, encoding_view(type(message)), from_attributes=True))


def unpack_map(data: bytes) -> dict[str, Any]:
    """Unpack bytes that must hold exactly one msgpack map with a supported version."""
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise ContractError(f"payload must be bytes, got {type(data).__name__}")
    if len(data) > MAX_MESSAGE_BYTES:
        raise ContractError(f"payload of {len(data)} bytes exceeds {MAX_MESSAGE_BYTES}")
    try:
        payload = msgpack.unpackb(
            bytes(data), raw=False, strict_map_key=True
        )
    except Exception as error:  # msgpack raises a wide family of types on garbage
        raise ContractError(f"payload is not valid msgpack: {error}") from None
    if not isinstance(payload, dict):
        raise ContractError(f"payload must be a msgpack map, got {type(payload).__name__}")
    check_version(payload.get("v"))
    return payload


def decode(message_type: type[M], data: bytes) -> M:
    """Decode and validate bytes as ``message_type``: the typed msgspec path first (a few
    microseconds), the field-by-field path for what it does not accept (and its message)."""
    if isinstance(data, (bytes, bytearray, memoryview)) and len(data) <= MAX_MESSAGE_BYTES:
        typed = decode_typed(message_type, data)
        if typed is not None:
            return typed
    return message_type.from_wire(unpack_map(data))


def decode_for_key(key: str, data: bytes) -> Message:
    """Decode bytes received on ``key`` as the message type that key carries."""
    return decode(message_type_for_key(key), data)
