"""Typed decoding of contract messages with msgspec, derived from the records' field specs.

Why: validating a decoded map field by field in Python costs ~30 us for a
``robot/state``; msgspec decodes msgpack straight into typed structs in C and checks
types, fixed lengths and bounds on the way. Each record's struct is generated from
its ``FieldSpec`` declarations, the one place the contract is written down
(``shared.contract.record.struct_for``, the struct a record's construction is checked
with too), so the checks are the same ones: finite (bounded) reals, exact vector lengths, non-negative
counts, text and map sizes, present required fields. What msgspec cannot express
(probabilities summing to one, unit quaternions) is checked on the decoded tuples.

``decode_typed`` returns None where it does not accept the bytes; the caller then runs
the reference path, which rejects them with the field-level message (or, should the
two ever disagree on valid input, accepts them): bad input costs more, never less safety.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import TypeVar

import msgspec

from shared.contract.messages import SCHEMA_VERSION, Message, TypedEvent
from shared.contract.record import Record, struct_builder, struct_for

R = TypeVar("R", bound=Record)


@cache
def _typed_decoder(record: type[R]) -> Callable[[bytes], R | None]:
    """The whole typed path of one record type, its lookups done once: a message's schema
    version and a typed event's kind (which ``struct_builder`` cannot see: it skips
    ``__post_init__``) are checked on the struct before the record is built."""
    decode = msgspec.msgpack.Decoder(struct_for(record)).decode
    build = struct_builder(record)
    version = SCHEMA_VERSION if issubclass(record, Message) else None
    kind = record.TOPIC.rsplit("/", 1)[1] if issubclass(record, TypedEvent) else None

    def decode_record(data: bytes) -> R | None:
        try:
            struct = decode(data)
        except (msgspec.DecodeError, msgspec.ValidationError):
            return None
        if version is not None and struct.v != version:  # type: ignore[attr-defined]
            return None
        if kind is not None and struct.kind != kind:  # type: ignore[attr-defined]
            return None
        return build(struct)

    return decode_record


def decode_typed(record: type[R], data: bytes) -> R | None:
    """The validated message, or None if the typed path does not accept these bytes."""
    return _typed_decoder(record)(data)
