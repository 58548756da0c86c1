"""Records: frozen dataclasses whose fields carry a :class:`FieldSpec`.

A record validates itself on construction, so a service cannot even build an
invalid message, and decoding is just ``from_wire`` of the unpacked map:
one mechanism for both directions.

The checks run in C where they can: each record has a msgspec struct generated from its
field specs (``struct_for``; decoding uses it too, ``shared.contract.typed``), and a
record's values are converted to it on construction. Where msgspec is stricter than the
specs (numpy scalars, ints beyond 64 bits) or the values are invalid, the field-by-field
checks run instead, and accept or name the field: bad input costs more, never less safety.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Any, Self, TypeVar

import msgspec
import msgspec.structs

from shared.contract.fields import FieldSpec, Probabilities, UnitQuaternion
from shared.errors import ContractError


def spec(field_spec: FieldSpec, *, doc: str, default: Any = dataclasses.MISSING) -> Any:
    """Declare a record field checked by ``field_spec`` and documented by ``doc``."""
    metadata = {"spec": field_spec, "doc": doc}
    if default is dataclasses.MISSING:
        return dataclasses.field(metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


@dataclass(frozen=True)
class Nested(FieldSpec):
    """A field holding another record, encoded as a nested map."""

    record: type[Record]

    def check(self, name: str, value: Any) -> Record:
        if isinstance(value, self.record):
            return value
        if not isinstance(value, dict):
            raise ContractError(f"field '{name}': expected a map, got {type(value).__name__}")
        return self.record.from_wire(value, context=name)

    def describe(self) -> str:
        inner = ", ".join(f.name for f in dataclasses.fields(self.record))
        return "{" + inner + "}"

    def msgspec_type(self) -> Any:
        return struct_for(self.record)


@dataclass(frozen=True)
class Optional(FieldSpec):
    """A field that may be absent or null; present values satisfy ``inner``."""

    inner: FieldSpec

    def check(self, name: str, value: Any) -> Any:
        return None if value is None else self.inner.check(name, value)

    def describe(self) -> str:
        return f"optional {self.inner.describe()}"

    def msgspec_type(self) -> Any:
        return self.inner.msgspec_type() | None


@dataclass(frozen=True, kw_only=True)
class Record:
    """Base of every validated map in the contract."""

    def __post_init__(self) -> None:
        if not construction_check(type(self))(self):
            self.check_each_field()

    def check_each_field(self) -> None:
        """The reference checks, field by field in Python: what the C path
        (``construction_check``) does not accept comes here, to be accepted after all or
        refused with the field's name and what it expects."""
        for field in dataclasses.fields(self):
            field_spec: FieldSpec = field.metadata["spec"]
            value = getattr(self, field.name)
            object.__setattr__(self, field.name, field_spec.check(field.name, value))

    @classmethod
    def required_on_wire(cls, field: dataclasses.Field) -> bool:
        """Whether bytes without ``field`` are refused: those without a default."""
        return field.default is dataclasses.MISSING

    @classmethod
    def from_wire(cls, mapping: dict[str, Any], *, context: str = "") -> Self:
        """Build a record from a decoded map; unknown keys are ignored (forward compatible)."""
        known = {}
        for field in dataclasses.fields(cls):
            if field.name in mapping:
                known[field.name] = mapping[field.name]
            elif field.default is dataclasses.MISSING:
                where = f" in '{context}'" if context else ""
                raise ContractError(
                    f"{cls.__name__}: missing required field '{field.name}'{where}; "
                    f"required: {', '.join(required_fields(cls))}"
                )
        return cls(**known)

    def to_wire(self) -> dict[str, Any]:
        """The msgpack-ready map: nested records become maps, tuples become arrays."""
        wire: dict[str, Any] = {}
        for name in field_names(type(self)):
            value = getattr(self, name)
            if value is None:
                continue
            wire[name] = _to_wire_value(value)
        return wire


def _to_wire_value(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_wire()
    if isinstance(value, tuple):
        return list(value)
    return value


@cache
def field_names(record: type[Record]) -> tuple[str, ...]:
    """The record's field names in order, looked up once: every message encoded asks, and
    ``dataclasses.fields`` builds its answer anew each time."""
    return tuple(f.name for f in dataclasses.fields(record))


def required_fields(record: type[Record]) -> list[str]:
    """Names of the fields a sender must always include (``Record.required_on_wire``)."""
    return [f.name for f in dataclasses.fields(record) if record.required_on_wire(f)]


R = TypeVar("R", bound=Record)


@cache
def struct_for(record: type[Record]) -> type[msgspec.Struct]:
    """A msgspec struct with the record's fields, required ones first (msgspec's rule)."""
    ordered = sorted(dataclasses.fields(record), key=lambda f: not record.required_on_wire(f))
    definition = [
        (f.name, f.metadata["spec"].msgspec_type())
        if record.required_on_wire(f)
        else (f.name, f.metadata["spec"].msgspec_type(), f.default)
        for f in ordered
    ]
    return msgspec.defstruct(f"{record.__name__}Wire", definition, forbid_unknown_fields=False)


@cache
def encoding_view(record: type[Record]) -> type[msgspec.Struct]:
    """A msgspec struct that encodes ``record`` as :meth:`Record.to_wire` maps it, in C.

    Its fields are the record's, in order, untyped (the record checked its values when it
    was built), nested records as their own views; each defaults to None and defaults are
    omitted, so a field left None is left out of the map as ``to_wire`` leaves it out (an
    older reader of a generic map refuses a nil where it expects a value).
    Why: ``to_wire`` and ``msgpack.packb`` cost 5 us for a ``robot/state``, converting to
    this view and encoding it a third of that, paid by every publisher for every message."""
    definition = []
    for f in dataclasses.fields(record):
        spec = f.metadata["spec"]
        inner = spec.inner if isinstance(spec, Optional) else spec
        kind = encoding_view(inner.record) | None if isinstance(inner, Nested) else Any
        definition.append((f.name, kind, None))
    return msgspec.defstruct(f"{record.__name__}Encoding", definition, omit_defaults=True)


@cache
def _finisher(record: type[Record]) -> Callable[[dict[str, Any], dict[str, Any] | None], bool]:
    """What is left once msgspec has checked a record's values, found once per record type:
    nested records built (or, on construction, the already checked record kept), and the
    rules msgspec cannot express. ``finish(values, given)`` does it in place on ``values``
    (canonical already: tuples of floats, bools, str) and returns False where the
    field-by-field checks would refuse them; ``given`` is what a constructor was passed."""
    nested, post_checks = [], []
    for f in dataclasses.fields(record):
        spec = f.metadata["spec"]
        inner = spec.inner if isinstance(spec, Optional) else spec
        if isinstance(inner, Nested):
            nested.append((f.name, inner.record, struct_builder(inner.record)))
        elif isinstance(inner, (Probabilities, UnitQuaternion)):
            post_checks.append((f.name, inner.holds))

    def finish(values: dict[str, Any], given: dict[str, Any] | None) -> bool:
        for name, nested_record, build_nested in nested:
            if values[name] is None:
                continue
            passed = None if given is None else given[name]
            if isinstance(passed, Record):  # a record is kept as it is, as ``Nested.check`` keeps it,
                if not isinstance(passed, nested_record):  # but only one of the field's type
                    return False
                values[name] = passed
            else:
                values[name] = build_nested(values[name])
                if values[name] is None:
                    return False
        for name, holds in post_checks:  # a loop, not all(): most records have none, and this runs per message
            if values[name] is not None and not holds(values[name]):
                return False
        return True

    return finish


@cache
def struct_builder(record: type[R]) -> Callable[[msgspec.Struct], R | None]:
    """How a struct msgspec checked becomes its record without re-running every field
    check; None when a rule msgspec cannot express fails. ``__post_init__`` is skipped:
    what it adds to the field checks (a message's version, a typed event's kind) is the
    caller's to check on the struct."""
    finish, asdict = _finisher(record), msgspec.structs.asdict

    def build(struct: msgspec.Struct) -> R | None:
        values = asdict(struct)
        if not finish(values, None):
            return None
        built = object.__new__(record)
        object.__setattr__(built, "__dict__", values)  # frozen dataclass: the checks ran in C, nothing to redo
        return built

    return build


@cache
def construction_check(record: type[R]) -> Callable[[R], bool]:
    """The checks of a record being constructed, run in C: its values converted to the
    record's struct (the checks decoding runs), finished as a decoded struct is, and
    written back canonical. False, changing nothing, where msgspec does not take them.

    Why: the field-by-field checks cost 20-40 us for a ``robot/state``, paid by every
    publisher for every message (the simulator at the control rate); this is a few."""
    struct_type, finish = struct_for(record), _finisher(record)
    convert, asdict = msgspec.convert, msgspec.structs.asdict

    def check(instance: R) -> bool:
        given = vars(instance)
        try:
            values = asdict(convert(given, struct_type, from_attributes=True))
        except Exception:  # noqa: BLE001 - ValidationError, or an object whose attributes raise (numpy scalars)
            return False
        if not finish(values, given):
            return False
        given.update(values)
        return True

    return check
