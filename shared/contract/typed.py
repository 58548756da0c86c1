"""Typed decoding of contract messages with msgspec, derived from the records' field specs.

Why: validating a decoded map field by field in Python costs ~30 us for a
``robot/state``; msgspec decodes msgpack straight into typed structs in C and checks
types, fixed lengths and bounds on the way. Each record's struct is generated from
its ``FieldSpec`` declarations (the one place the contract is written down), so the
checks are the same ones: finite (bounded) reals, exact vector lengths, non-negative
counts, text and map sizes, present required fields. What msgspec cannot express
(probabilities summing to one, unit quaternions) is checked on the decoded tuples.

``decode_typed`` returns None where it does not accept the bytes; the caller then runs
the reference path, which rejects them with the field-level message (or, should the
two ever disagree on valid input, accepts them): bad input costs more, never less safety.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable
from functools import cache
from typing import Annotated, Any, TypeVar

import msgspec
import msgspec.structs

from shared.contract.fields import (
    MAX_MAP_ENTRIES,
    MAX_TRACE_STAGES,
    STAGE_NAME_CHARS,
    Count,
    FieldSpec,
    Flag,
    Flags,
    Mapping,
    Probabilities,
    Real,
    Scalar,
    StageTimes,
    Text,
    UnitQuaternion,
    Vector,
)
from shared.contract.messages import SCHEMA_VERSION, Message, TypedEvent
from shared.contract.record import Nested, Optional, Record

R = TypeVar("R", bound=Record)

_FLOAT_MAX = sys.float_info.max  # bounds that also reject inf and NaN


def _real(spec: Real) -> Any:
    return Annotated[float, msgspec.Meta(ge=max(spec.minimum, -_FLOAT_MAX), le=min(spec.maximum, _FLOAT_MAX))]


def _text(spec: Text) -> Any:
    return Annotated[str, msgspec.Meta(max_length=spec.max_chars)]


def _type_for(spec: FieldSpec) -> Any:
    """The msgspec type that accepts exactly the values ``spec.check`` accepts (post-checks aside)."""
    if isinstance(spec, Optional):
        return _type_for(spec.inner) | None
    if isinstance(spec, Nested):
        return struct_for(spec.record)
    if isinstance(spec, Vector):  # Probabilities and UnitQuaternion too; their extra rule is a post-check
        return tuple[(_real(spec.element),) * spec.length]  # type: ignore[misc]
    if isinstance(spec, Flags):
        return tuple[(bool,) * spec.length]  # type: ignore[misc]
    if isinstance(spec, Real):
        return _real(spec)
    if isinstance(spec, Count):
        return Annotated[int, msgspec.Meta(ge=0)]
    if isinstance(spec, Flag):
        return bool
    if isinstance(spec, Text):
        return _text(spec)
    if isinstance(spec, Scalar):
        return bool | int | _real(Real()) | _text(Text())
    if isinstance(spec, StageTimes):
        row = tuple[_text(Text(STAGE_NAME_CHARS)), _real(spec.stamp), _real(spec.stamp)]
        return Annotated[tuple[row, ...], msgspec.Meta(max_length=MAX_TRACE_STAGES)]
    if isinstance(spec, Mapping):
        return Annotated[dict[_text(Text()), _type_for(spec.value)], msgspec.Meta(max_length=MAX_MAP_ENTRIES)]
    raise TypeError(f"no msgspec type for field spec {type(spec).__name__}; add it to shared.contract.typed")


def _required_on_wire(record: type[Record], field: dataclasses.Field) -> bool:
    """Fields without a default, and a message's version: the constructor defaults ``v``
    but bytes without one are refused (``check_version``)."""
    return field.default is dataclasses.MISSING or (issubclass(record, Message) and field.name == "v")


@cache
def struct_for(record: type[Record]) -> type[msgspec.Struct]:
    """A msgspec struct with the record's fields, required ones first (msgspec's rule)."""
    fields = dataclasses.fields(record)
    ordered = sorted(fields, key=lambda f: not _required_on_wire(record, f))
    definition = [
        (f.name, _type_for(f.metadata["spec"]))
        if _required_on_wire(record, f)
        else (f.name, _type_for(f.metadata["spec"]), f.default)
        for f in ordered
    ]
    return msgspec.defstruct(f"{record.__name__}Wire", definition, forbid_unknown_fields=False)


@cache
def _builder(record: type[R]) -> Callable[[msgspec.Struct], R | None]:
    """How a decoded struct becomes its record without re-running every field check: which
    fields nest records (built the same way) and which still need a post-check, found once
    per record type. The builder returns None when a post-check fails; the values are
    already canonical (tuples of floats, bools, str)."""
    nested, post_checks = [], []
    for f in dataclasses.fields(record):
        spec = f.metadata["spec"]
        inner = spec.inner if isinstance(spec, Optional) else spec
        if isinstance(inner, Nested):
            nested.append((f.name, _builder(inner.record)))
        elif isinstance(inner, (Probabilities, UnitQuaternion)):
            post_checks.append((f.name, inner.holds))
    asdict, assign = msgspec.structs.asdict, object.__setattr__

    def build(struct: msgspec.Struct) -> R | None:
        values = asdict(struct)
        for name, build_nested in nested:
            value = values[name]
            if value is not None:
                value = values[name] = build_nested(value)
                if value is None:
                    return None
        for name, holds in post_checks:
            value = values[name]
            if value is not None and not holds(value):
                return None
        built = object.__new__(record)
        assign(built, "__dict__", values)  # frozen dataclass: the checks ran in C, nothing to redo
        return built

    return build


@cache
def _typed_decoder(record: type[R]) -> Callable[[bytes], R | None]:
    """The whole typed path of one record type, its lookups done once: a message's schema
    version and a typed event's kind (which ``_builder`` cannot see: it skips
    ``__post_init__``) are checked on the struct before the record is built."""
    decode = msgspec.msgpack.Decoder(struct_for(record)).decode
    build = _builder(record)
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
