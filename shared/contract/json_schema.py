"""JSON Schemas of the contract messages, generated from the same field specs that validate them.

Viewers (Foxglove, the MCAP tools) display a channel's fields from its schema;
deriving the schema from the declarations keeps it exactly the contract.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from shared.contract.fields import (
    MAX_TRACE_STAGES,
    Count,
    FieldSpec,
    Flag,
    Flags,
    Mapping,
    Real,
    Scalar,
    StageTimes,
    Text,
    Vector,
)
from shared.contract.messages import Message
from shared.contract.record import Nested, Optional, Record


def field_schema(spec: FieldSpec) -> dict[str, Any]:
    """The JSON Schema of one field spec."""
    if isinstance(spec, Optional):
        return field_schema(spec.inner)
    if isinstance(spec, Nested):
        return record_schema(spec.record)
    if isinstance(spec, Vector):
        return {"type": "array", "items": field_schema(spec.element), "minItems": spec.length,
                "maxItems": spec.length}
    if isinstance(spec, Flags):
        return {"type": "array", "items": {"type": "boolean"}, "minItems": spec.length, "maxItems": spec.length}
    if isinstance(spec, Mapping):
        return {"type": "object", "additionalProperties": field_schema(spec.value)}
    if isinstance(spec, Real):
        return {"type": "number"}
    if isinstance(spec, Count):
        return {"type": "integer", "minimum": 0}
    if isinstance(spec, Flag):
        return {"type": "boolean"}
    if isinstance(spec, Text):
        return {"type": "string", "maxLength": spec.max_chars}
    if isinstance(spec, Scalar):
        return {"type": ["number", "boolean", "string"]}
    if isinstance(spec, StageTimes):
        row = {"type": "array", "prefixItems": [{"type": "string"}, {"type": "number"}, {"type": "number"}],
               "minItems": 3, "maxItems": 3}
        return {"type": "array", "items": row, "maxItems": MAX_TRACE_STAGES}
    raise TypeError(f"no JSON Schema for field spec {type(spec).__name__}")


def record_schema(record: type[Record]) -> dict[str, Any]:
    """An object schema: every field with its description; required ones listed."""
    properties, required = {}, []
    for field in dataclasses.fields(record):
        spec = field.metadata["spec"]
        properties[field.name] = {**field_schema(spec), "description": field.metadata["doc"]}
        if field.default is dataclasses.MISSING:
            required.append(field.name)
    return {"type": "object", "properties": properties, "required": required}


def message_schema(message_type: type[Message]) -> dict[str, Any]:
    """The schema of one message type, titled ``handover.<Type>``."""
    return {"title": f"handover.{message_type.__name__}", **record_schema(message_type)}
