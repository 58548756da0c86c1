"""Bounds-checked little-endian reading and writing for NatNet packets.

Every read names the field it reads, so a truncated or corrupt packet raises
:class:`NatNetProtocolError` saying where, never ``struct.error`` or ``IndexError``.
Counts are checked against the bytes left before any loop runs, so random bytes
cannot make the parser allocate or spin on a huge count.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from typing import TypeVar

from shared.mocap.errors import NatNetProtocolError

T = TypeVar("T")
Vec3 = tuple[float, float, float]

_STRUCTS: dict[str, struct.Struct] = {}


def _struct(fmt: str) -> struct.Struct:
    cached = _STRUCTS.get(fmt)
    if cached is None:
        cached = _STRUCTS[fmt] = struct.Struct("<" + fmt)
    return cached


class ByteReader:
    """Reads fields from one packet payload; ``what`` names the message in errors."""

    def __init__(self, data: bytes | bytearray | memoryview, what: str) -> None:
        self._data = bytes(data)
        self._offset = 0
        self._what = what

    @property
    def offset(self) -> int:
        return self._offset

    @property
    def remaining(self) -> int:
        return len(self._data) - self._offset

    def fail(self, message: str) -> NatNetProtocolError:
        return NatNetProtocolError(f"{self._what}: {message} (at byte {self._offset} of {len(self._data)})")

    def unpack(self, fmt: str, field: str) -> tuple:
        layout = _struct(fmt)
        if layout.size > self.remaining:
            raise self.fail(f"truncated reading {field} ({layout.size} bytes needed, {self.remaining} left)")
        values = layout.unpack_from(self._data, self._offset)
        self._offset += layout.size
        return values

    def one(self, fmt: str, field: str) -> int | float:
        return self.unpack(fmt, field)[0]

    def vec3(self, field: str) -> Vec3:
        x, y, z = self.unpack("fff", field)
        return (x, y, z)

    def count(self, field: str, min_item_bytes: int) -> int:
        """An int32 count that the remaining bytes can actually hold."""
        value = int(self.one("i", field))
        if value < 0 or value * min_item_bytes > self.remaining:
            raise self.fail(f"{field} {value} does not fit the {self.remaining} bytes left")
        return value

    def cstring(self, field: str) -> str:
        end = self._data.find(b"\0", self._offset)
        if end < 0:
            raise self.fail(f"unterminated string {field}")
        text = self._data[self._offset : end].decode("utf-8", errors="replace")
        self._offset = end + 1
        return text

    def repeat(self, count: int, parse_item: Callable[[ByteReader], T]) -> tuple[T, ...]:
        return tuple(parse_item(self) for _ in range(count))

    def expect_end(self) -> None:
        if self.remaining:
            raise self.fail(f"{self.remaining} unexpected bytes after the last field")


class ByteWriter:
    """Appends little-endian fields; the mirror of :class:`ByteReader` for the packet builder."""

    def __init__(self) -> None:
        self._buffer = bytearray()

    def pack(self, fmt: str, *values: int | float) -> None:
        self._buffer += _struct(fmt).pack(*values)

    def cstring(self, text: str) -> None:
        self._buffer += text.encode("utf-8") + b"\0"

    def raw(self, data: bytes) -> None:
        self._buffer += data

    def getvalue(self) -> bytes:
        return bytes(self._buffer)
