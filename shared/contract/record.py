"""Records: frozen dataclasses whose fields carry a :class:`FieldSpec`.

A record validates itself on construction, so a service cannot even build an
invalid message, and decoding is just ``from_wire`` of the unpacked map:
one mechanism for both directions.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Self

from shared.contract.fields import FieldSpec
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


@dataclass(frozen=True)
class Optional(FieldSpec):
    """A field that may be absent or null; present values satisfy ``inner``."""

    inner: FieldSpec

    def check(self, name: str, value: Any) -> Any:
        return None if value is None else self.inner.check(name, value)

    def describe(self) -> str:
        return f"optional {self.inner.describe()}"


@dataclass(frozen=True, kw_only=True)
class Record:
    """Base of every validated map in the contract."""

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            field_spec: FieldSpec = field.metadata["spec"]
            value = getattr(self, field.name)
            object.__setattr__(self, field.name, field_spec.check(field.name, value))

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
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if value is None:
                continue
            wire[field.name] = _to_wire_value(value)
        return wire


def _to_wire_value(value: Any) -> Any:
    if isinstance(value, Record):
        return value.to_wire()
    if isinstance(value, tuple):
        return list(value)
    return value


def required_fields(record: type[Record]) -> list[str]:
    """Names of the fields a sender must always include."""
    return [f.name for f in dataclasses.fields(record) if f.default is dataclasses.MISSING]
