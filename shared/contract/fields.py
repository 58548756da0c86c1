"""Field specifications: how one message field is checked and normalised.

Each spec turns a decoded msgpack value into the canonical Python value
(tuples of floats, bools, str) or raises :class:`ContractError` naming the
field and what was expected; it also names the msgspec type that runs the
same checks in C (``msgspec_type``), the path construction and decoding take
first. Specs are attached to dataclass fields through ``metadata={"spec": ...}``
so one declaration drives construction, decoding and the README's key table.
"""

from __future__ import annotations

import math
import sys
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from typing import Annotated, Any

import msgspec

from shared.errors import ContractError

MAX_TEXT_CHARS = 256
MAX_MAP_ENTRIES = 64
MAX_TRACE_STAGES = 16
STAGE_NAME_CHARS = 32


_FLOAT_MAX = sys.float_info.max  # bounds that also refuse inf and NaN


def _norm(values: tuple[float, ...]) -> float:
    return math.hypot(*values)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@cache
def _checked_in_c(spec: FieldSpec) -> Callable[[Any], Any]:
    """``spec``'s checks run by msgspec, raising ``msgspec.ValidationError``: the value
    converted into a one-field struct (msgspec keeps a struct's compiled types; a bare type
    it compiles on every call, at ten times the cost)."""
    holder = msgspec.defstruct(f"{type(spec).__name__}Check", [("value", spec.msgspec_type())])
    return lambda value: msgspec.convert({"value": value}, holder).value


class FieldSpec(ABC):
    """Checks one field of a message and returns its canonical value."""

    @abstractmethod
    def check(self, name: str, value: Any) -> Any:
        """Return the canonical form of ``value`` or raise ContractError."""

    @abstractmethod
    def describe(self) -> str:
        """A short human description, used in error messages and docs."""

    @abstractmethod
    def msgspec_type(self) -> Any:
        """The msgspec type that accepts exactly what ``check`` accepts, as the same canonical
        values (the rules it cannot express aside: ``Probabilities``, ``UnitQuaternion``).
        It lets msgspec run the checks in C (``shared.contract.record.struct_for``)."""


@dataclass(frozen=True)
class Real(FieldSpec):
    """A finite real number, optionally bounded."""

    minimum: float = -math.inf
    maximum: float = math.inf

    def check(self, name: str, value: Any) -> float:
        if not _is_number(value):
            raise ContractError(f"field '{name}': expected a number, got {type(value).__name__}")
        number = float(value)
        if not math.isfinite(number):
            raise ContractError(f"field '{name}': must be finite, got {number}")
        if not self.minimum <= number <= self.maximum:
            raise ContractError(
                f"field '{name}': {number} outside [{self.minimum}, {self.maximum}]"
            )
        return number

    def describe(self) -> str:
        return "float"

    def msgspec_type(self) -> Any:
        return Annotated[float, msgspec.Meta(ge=max(self.minimum, -_FLOAT_MAX), le=min(self.maximum, _FLOAT_MAX))]


@dataclass(frozen=True)
class Count(FieldSpec):
    """A non-negative integer (sequence numbers, counters)."""

    def check(self, name: str, value: Any) -> int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ContractError(f"field '{name}': expected an integer, got {type(value).__name__}")
        if value < 0:
            raise ContractError(f"field '{name}': must be >= 0, got {value}")
        return value

    def describe(self) -> str:
        return "int >= 0"

    def msgspec_type(self) -> Any:
        return Annotated[int, msgspec.Meta(ge=0)]


@dataclass(frozen=True)
class Flag(FieldSpec):
    """A boolean."""

    def check(self, name: str, value: Any) -> bool:
        if not isinstance(value, bool):
            raise ContractError(f"field '{name}': expected true/false, got {type(value).__name__}")
        return value

    def describe(self) -> str:
        return "bool"

    def msgspec_type(self) -> Any:
        return bool


@dataclass(frozen=True)
class Text(FieldSpec):
    """A short UTF-8 string."""

    max_chars: int = MAX_TEXT_CHARS

    def check(self, name: str, value: Any) -> str:
        if not isinstance(value, str):
            raise ContractError(f"field '{name}': expected a string, got {type(value).__name__}")
        if len(value) > self.max_chars:
            raise ContractError(f"field '{name}': longer than {self.max_chars} characters")
        return value

    def describe(self) -> str:
        return "str"

    def msgspec_type(self) -> Any:
        return Annotated[str, msgspec.Meta(max_length=self.max_chars)]


@dataclass(frozen=True)
class Vector(FieldSpec):
    """A fixed-length array of finite reals (positions in m, joints in rad)."""

    length: int
    element: Real = Real()

    def check(self, name: str, value: Any) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)):
            raise ContractError(
                f"field '{name}': expected an array of {self.length} numbers, "
                f"got {type(value).__name__}"
            )
        if len(value) != self.length:
            raise ContractError(
                f"field '{name}': expected {self.length} numbers, got {len(value)}"
            )
        return tuple(self.element.check(f"{name}[{i}]", item) for i, item in enumerate(value))

    def describe(self) -> str:
        return f"[{self.length}] float"

    def msgspec_type(self) -> Any:  # Probabilities and UnitQuaternion too: their own rule is a post-check
        return tuple[(self.element.msgspec_type(),) * self.length]  # type: ignore[misc]


@dataclass(frozen=True)
class Probabilities(Vector):
    """A probability vector: entries in [0, 1] summing to one (within tolerance)."""

    element: Real = Real(0.0, 1.0)
    tolerance: float = 1e-3

    def check(self, name: str, value: Any) -> tuple[float, ...]:
        probabilities = super().check(name, value)
        if not self.holds(probabilities):
            raise ContractError(f"field '{name}': probabilities sum to {math.fsum(probabilities):.6f}, not 1")
        return probabilities

    def holds(self, probabilities: tuple[float, ...]) -> bool:
        """Whether checked entries sum to one within the tolerance."""
        return abs(math.fsum(probabilities) - 1.0) <= self.tolerance

    def describe(self) -> str:
        return f"[{self.length}] probability"


@dataclass(frozen=True)
class UnitQuaternion(Vector):
    """A unit quaternion; the field name states its layout (``quat_wxyz``)."""

    length: int = 4
    tolerance: float = 1e-3

    def check(self, name: str, value: Any) -> tuple[float, ...]:
        quaternion = super().check(name, value)
        if not self.holds(quaternion):
            raise ContractError(f"field '{name}': quaternion norm {_norm(quaternion):.6f}, not 1")
        return quaternion

    def holds(self, quaternion: tuple[float, ...]) -> bool:
        """Whether checked components have unit norm within the tolerance."""
        return abs(_norm(quaternion) - 1.0) <= self.tolerance

    def describe(self) -> str:
        return "[4] unit quaternion"


@dataclass(frozen=True)
class Flags(FieldSpec):
    """A fixed-length array of booleans (per-hand flags: left, right)."""

    length: int

    def check(self, name: str, value: Any) -> tuple[bool, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != self.length:
            raise ContractError(f"field '{name}': expected {self.length} booleans")
        return tuple(Flag().check(f"{name}[{i}]", item) for i, item in enumerate(value))

    def describe(self) -> str:
        return f"[{self.length}] bool"

    def msgspec_type(self) -> Any:
        return tuple[(bool,) * self.length]  # type: ignore[misc]


@dataclass(frozen=True)
class Mapping(FieldSpec):
    """A small string-keyed map whose values all satisfy one spec."""

    value: FieldSpec

    def check(self, name: str, value: Any) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise ContractError(f"field '{name}': expected a map, got {type(value).__name__}")
        if len(value) > MAX_MAP_ENTRIES:
            raise ContractError(f"field '{name}': more than {MAX_MAP_ENTRIES} entries")
        checked = {}
        for key, item in value.items():
            Text().check(f"{name} key", key)
            checked[key] = self.value.check(f"{name}.{key}", item)
        return checked

    def describe(self) -> str:
        return f"map str -> {self.value.describe()}"

    def msgspec_type(self) -> Any:
        return Annotated[dict[Text().msgspec_type(), self.value.msgspec_type()], msgspec.Meta(max_length=MAX_MAP_ENTRIES)]


@dataclass(frozen=True)
class Scalar(FieldSpec):
    """Any one of: finite number, bool, short string (event details)."""

    def check(self, name: str, value: Any) -> float | int | bool | str:
        if isinstance(value, bool):
            return value
        if isinstance(value, int):
            return value
        if isinstance(value, float):
            return Real().check(name, value)
        return Text().check(name, value)

    def describe(self) -> str:
        return "number, bool or str"

    def msgspec_type(self) -> Any:
        return bool | int | Real().msgspec_type() | Text().msgspec_type()


@dataclass(frozen=True)
class StageTimes(FieldSpec):
    """A latency trace: up to ``MAX_TRACE_STAGES`` rows ``[stage, received_s, published_s]``
    (a short name and two finite wall-clock stamps), oldest stage first."""

    stamp: Real = Real(0.0, 1e12)

    def check(self, name: str, value: Any) -> tuple[tuple[str, float, float], ...]:
        try:  # the same checks in C at a tenth of the cost: every stage checks the trace it extends
            return _checked_in_c(self)(value)
        except (msgspec.ValidationError, TypeError):  # refused, or not plain lists and numbers: the rows
            return self.check_rows(name, value)  # below accept it after all, or name what is wrong

    def check_rows(self, name: str, value: Any) -> tuple[tuple[str, float, float], ...]:
        """The reference checks, row by row in Python (what ``check`` runs in C first)."""
        if not isinstance(value, (list, tuple)) or len(value) > MAX_TRACE_STAGES:
            raise ContractError(f"field '{name}': expected at most {MAX_TRACE_STAGES} [stage, received_s, published_s] rows")
        rows = []
        for i, row in enumerate(value):
            if not isinstance(row, (list, tuple)) or len(row) != 3:
                raise ContractError(f"field '{name}[{i}]': expected [stage, received_s, published_s]")
            stage = Text(STAGE_NAME_CHARS).check(f"{name}[{i}][0]", row[0])
            rows.append((stage, self.stamp.check(f"{name}[{i}][1]", row[1]), self.stamp.check(f"{name}[{i}][2]", row[2])))
        return tuple(rows)

    def describe(self) -> str:
        return f"[<= {MAX_TRACE_STAGES}] [stage, received_s, published_s]"

    def msgspec_type(self) -> Any:
        row = tuple[Text(STAGE_NAME_CHARS).msgspec_type(), self.stamp.msgspec_type(), self.stamp.msgspec_type()]
        return Annotated[tuple[row, ...], msgspec.Meta(max_length=MAX_TRACE_STAGES)]
