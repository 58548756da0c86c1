"""Comparing a recorded output with a rebuilt (or live) one, and summing up a stage's differences.

Every field beyond ``v``, ``seq``, ``stamp`` and ``trace`` (wall clocks of the bus, not of the
stage's computation) is compared: numbers and
booleans by absolute difference (a bool as 0/1), strings and structure by
equality (a mismatch is an infinite difference), so one number per message says
how far apart the two are and which field it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from shared.contract import Message

IGNORED_FIELDS = ("v", "seq", "stamp", "trace")


def _difference(a: Any, b: Any) -> float:
    if a is None and b is None:
        return 0.0
    if isinstance(a, (bool, int, float)) and isinstance(b, (bool, int, float)):
        return abs(float(a) - float(b))
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return max((_difference(x, y) for x, y in zip(a, b)), default=0.0)
    if isinstance(a, dict) and isinstance(b, dict):
        return max((_difference(a.get(k), b.get(k)) for k in set(a) | set(b)), default=0.0)
    return 0.0 if a == b else math.inf


def field_differences(recorded: Message, other: Message, ignored: tuple[str, ...] = IGNORED_FIELDS,
                      ) -> dict[str, float]:
    """Per field, how far ``other`` is from ``recorded``."""
    a, b = recorded.to_wire(), other.to_wire()
    return {name: _difference(a.get(name), b.get(name)) for name in sorted(set(a) | set(b)) if name not in ignored}


def _plain(value: Any) -> Any:
    return value if isinstance(value, (int, float, str, bool, list, dict)) or value is None else str(value)


@dataclass
class Divergence:
    """The first output that differs beyond the tolerance, and where it came from."""

    seq: int
    origin: float
    log_time_ns: int
    field: str
    difference: float
    recorded: Any
    other: Any

    def as_dict(self) -> dict[str, Any]:
        return {"seq": self.seq, "origin": self.origin, "log_time_ns": self.log_time_ns, "field": self.field,
                "difference": self.difference, "recorded": _plain(self.recorded), "rebuilt": _plain(self.other)}


@dataclass
class DiffStats:
    """Differences of one stage's outputs: count, max and p99, per field, the first divergence."""

    tolerance: float
    ignored: tuple[str, ...] = IGNORED_FIELDS
    compared: int = 0
    per_message: list[float] = field(default_factory=list)
    per_field: dict[str, float] = field(default_factory=dict)
    first: Divergence | None = None

    def add(self, recorded: Message, other: Message | None, log_time_ns: int) -> float:
        """Compare one output (None: the rebuilt stage produced nothing); the largest difference."""
        if other is None:
            diffs = {"(output)": math.inf}
        else:
            diffs = field_differences(recorded, other, self.ignored)
        worst_field = max(diffs, key=diffs.__getitem__)
        worst = diffs[worst_field]
        self.compared += 1
        self.per_message.append(worst)
        for name, value in diffs.items():
            self.per_field[name] = max(self.per_field.get(name, 0.0), value)
        if worst > self.tolerance and self.first is None:
            rec_wire, other_wire = recorded.to_wire(), other.to_wire() if other is not None else {}
            self.first = Divergence(recorded.seq, recorded.origin, log_time_ns, worst_field, worst,
                                    rec_wire.get(worst_field), other_wire.get(worst_field))
        return worst

    @property
    def max(self) -> float:
        return max(self.per_message, default=0.0)

    @property
    def p99(self) -> float:
        finite = np.asarray(self.per_message, dtype=float)
        return float(np.percentile(finite, 99, method="higher")) if finite.size else 0.0

    @property
    def beyond_tolerance(self) -> int:
        return sum(1 for value in self.per_message if value > self.tolerance)

    def as_dict(self) -> dict[str, Any]:
        return {"compared": self.compared, "max": self.max, "p99": self.p99,
                "beyond_tolerance": self.beyond_tolerance, "per_field_max": dict(self.per_field),
                "first_divergence": self.first.as_dict() if self.first else None}
