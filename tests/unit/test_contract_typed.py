"""The typed (msgspec) decoding path accepts only what the field-by-field reference accepts."""

from __future__ import annotations

import math

import msgpack
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.contract import MESSAGE_TYPES, encode
from shared.contract.typed import decode_typed
from shared.errors import ContractError
from tests.unit.test_contract import EXAMPLES, msgpack_values


def _reference(message_type, data: bytes):  # type: ignore[no-untyped-def]
    """The field-by-field path alone, as ``decode`` was before the typed path."""
    from shared.contract.codec import unpack_map

    try:
        return message_type.from_wire(unpack_map(data))
    except ContractError:
        return None


def test_every_example_takes_the_typed_path_and_equals_the_reference() -> None:
    for message in EXAMPLES:
        data = encode(message)
        typed = decode_typed(type(message), data)
        assert typed is not None and typed == message == _reference(type(message), data)
        assert type(typed) is type(message)


def test_typed_path_refuses_what_the_contract_forbids() -> None:
    state = msgpack.unpackb(encode(EXAMPLES[2]))
    cases = {
        "nan joint": ("q", [math.nan] + state["q"][1:]),
        "inf joint": ("q", [math.inf] + state["q"][1:]),
        "13 joints": ("q", state["q"][:13]),
        "joint out of range": ("q", [11.0] + state["q"][1:]),
        "bool as number": ("gripper", [True, 0.0]),
        "open too wide": ("gripper", [0.09, 0.0]),
        "non-unit quaternion": ("object", {**state["object"], "quat_wxyz": [2.0, 0.0, 0.0, 0.0]}),
        "missing nested field": ("hands", {"left": [0.0, 0.0, 1.0]}),
        "negative seq": ("seq", -1),
        "version 2": ("v", 2),
    }
    for name, (key, value) in cases.items():
        data = msgpack.packb({**state, key: value})
        assert decode_typed(type(EXAMPLES[2]), data) is None, name
        assert _reference(type(EXAMPLES[2]), data) is None, name
    without_version = {k: v for k, v in state.items() if k != "v"}
    assert decode_typed(type(EXAMPLES[2]), msgpack.packb(without_version)) is None


@settings(max_examples=400, deadline=None)
@given(index=st.integers(0, len(EXAMPLES) - 1), field=st.integers(0, 20), value=msgpack_values)
def test_typed_path_never_accepts_what_the_reference_rejects(index: int, field: int, value: object) -> None:
    message = EXAMPLES[index]
    wire = msgpack.unpackb(encode(message))
    keys = sorted(wire)
    wire[keys[field % len(keys)]] = value
    data = msgpack.packb(wire, use_bin_type=True)
    typed = decode_typed(type(message), data)
    if typed is not None:
        assert typed == _reference(type(message), data)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=256))
def test_random_bytes_never_pass_the_typed_path_alone(data: bytes) -> None:
    for message_type in MESSAGE_TYPES:
        typed = decode_typed(message_type, data)
        if typed is not None:
            assert typed == _reference(message_type, data)
