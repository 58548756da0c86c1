"""The typed (msgspec) paths, decoding and construction, accept only what the field-by-field
reference accepts, and give the same canonical values."""

from __future__ import annotations

import math

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.contract import MESSAGE_TYPES, encode
from shared.contract.record import construction_check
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


def _unchecked(message_type, values: dict):  # type: ignore[no-untyped-def]
    """A record holding ``values`` as given, no check run yet."""
    instance = object.__new__(message_type)
    vars(instance).update(values)
    return instance


def _construction_outcomes(message_type, values: dict):  # type: ignore[no-untyped-def]
    """(the C path's record or None, the reference checks' record or None) for ``values``."""
    typed = _unchecked(message_type, values)
    reference = _unchecked(message_type, values)
    try:
        reference.check_each_field()
    except ContractError:
        reference = None
    return (typed if construction_check(message_type)(typed) else None), reference


def test_every_example_is_checked_in_c_on_construction_as_the_reference_checks_it() -> None:
    for message in EXAMPLES:
        wire_values = {name: msgpack.unpackb(encode(message)).get(name) for name in vars(message)}
        typed, reference = _construction_outcomes(type(message), wire_values)  # lists, nested maps
        assert typed is not None and vars(typed) == vars(reference) == vars(message)
        for name, value in vars(typed).items():
            assert type(value) is type(getattr(message, name)), name  # canonical: tuples, records


def test_construction_keeps_a_nested_record_of_its_type_and_refuses_another() -> None:
    state = EXAMPLES[2]
    hands = state.hands
    typed, _ = _construction_outcomes(type(state), {**vars(state)})
    assert typed is not None and typed.hands is hands
    look_alike = EXAMPLES[1]  # a ReceiverHands: it has the HandPair's left and right too
    typed, reference = _construction_outcomes(type(state), {**vars(state), "hands": look_alike})
    assert typed is None and reference is None
    with pytest.raises(ContractError, match="hands"):
        type(state)(**{**vars(state), "hands": look_alike})


@settings(max_examples=400, deadline=None)
@given(index=st.integers(0, len(EXAMPLES) - 1), field=st.integers(0, 20),
       value=msgpack_values | st.builds(np.float64, st.floats()) | st.builds(np.int64, st.integers(-5, 5))
       | st.lists(st.floats(), min_size=3, max_size=3).map(np.array))
def test_construction_in_c_never_accepts_what_the_reference_refuses(index: int, field: int, value: object) -> None:
    message = EXAMPLES[index]
    values = dict(vars(message))
    names = sorted(values)
    values[names[field % len(names)]] = value
    typed, reference = _construction_outcomes(type(message), values)
    if typed is not None:
        assert reference is not None and vars(typed) == vars(reference)
        assert [type(v) for v in vars(typed).values()] == [type(v) for v in vars(reference).values()]
