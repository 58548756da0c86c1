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
from dataclasses import dataclass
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
def _decoder(record: type[Record]) -> msgspec.msgpack.Decoder:
    return msgspec.msgpack.Decoder(struct_for(record))


@dataclass(frozen=True)
class _Plan:
    """What a decoded struct still needs to become its record (found once per record type)."""

    nested: tuple[tuple[str, type[Record]], ...]
    post_checks: tuple[tuple[str, Probabilities | UnitQuaternion], ...]


@cache
def _plan(record: type[Record]) -> _Plan:
    nested, post_checks = [], []
    for f in dataclasses.fields(record):
        spec = f.metadata["spec"]
        inner = spec.inner if isinstance(spec, Optional) else spec
        if isinstance(inner, Nested):
            nested.append((f.name, inner.record))
        elif isinstance(inner, (Probabilities, UnitQuaternion)):
            post_checks.append((f.name, inner))
    return _Plan(tuple(nested), tuple(post_checks))


def _build(record: type[R], struct: msgspec.Struct) -> R | None:
    """The record from its decoded struct without re-running every field check; None when a
    post-check fails. Values are already canonical (tuples of floats, bools, str)."""
    values = msgspec.structs.asdict(struct)
    plan = _plan(record)
    for name, inner in plan.nested:
        if values[name] is not None:
            values[name] = _build(inner, values[name])
            if values[name] is None:
                return None
    for name, spec in plan.post_checks:
        if values[name] is not None and not spec.holds(values[name]):
            return None
    built = object.__new__(record)
    built.__dict__.update(values)  # frozen dataclass: the checks ran in C, nothing to redo
    return built


def decode_typed(record: type[R], data: bytes) -> R | None:
    """The validated message, or None if the typed path does not accept these bytes."""
    try:
        struct = _decoder(record).decode(data)
    except (msgspec.DecodeError, msgspec.ValidationError):
        return None
    if issubclass(record, Message) and (struct.v != SCHEMA_VERSION):  # type: ignore[attr-defined]
        return None
    # _build skips __post_init__, so the kind a typed event's key implies is checked here
    if issubclass(record, TypedEvent) and struct.kind != record.TOPIC.rsplit("/", 1)[1]:  # type: ignore[attr-defined]
        return None
    return _build(record, struct)
