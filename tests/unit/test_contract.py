"""The v1 message contract: round trips, strict rejection, fuzzed decoding."""

from __future__ import annotations

import dataclasses
import math

import msgpack
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.contract import (
    MESSAGE_TYPES,
    Event,
    FrankaConnection,
    FrankaFault,
    FrankaStream,
    GripPlan,
    HandoverEnd,
    HandoverStart,
    TrialRequest,
    HandPair,
    HandsPlan,
    ObjectPose,
    ReceiverHands,
    RobotCommand,
    RobotState,
    ServiceStats,
    decode,
    decode_for_key,
    encode,
    message_type_for_key,
    topic_key,
)
from shared.errors import ContractError

Q = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8] * 2

EXAMPLES = [
    ReceiverHands(left=[0.9, 0.2, 1.1], right=[0.9, -0.2, 1.1], object=[0.6, 0.0, 1.1], phase="reach"),
    ReceiverHands(left=[0.9, 0.2, 1.1], right=[0.9, -0.2, 1.1]),
    RobotState(
        q=Q,
        hands=HandPair(left=[0.5, 0.2, 1.0], right=[0.5, -0.2, 1.0]),
        gripper=[0.0, 0.04],
        object=ObjectPose(position=[0.5, 0.0, 1.0], quat_wxyz=[1.0, 0.0, 0.0, 0.0]),
        held_by_robot=[True, True],
        held_by_receiver=[False, False],
        dropped=False,
    ),
    HandsPlan(left=[0.5, 0.2, 1.0], right=[0.5, -0.2, 1.0], phase=[0.7, 0.2, 0.1], controller="hsmm"),
    GripPlan(
        left=[0.5, 0.2, 1.0], right=[0.5, -0.2, 1.0], grip=[0.0, 0.4, 0.0], status="qp",
        phase=[0.7, 0.2, 0.1], width_error_m=1e-5,
    ),
    RobotCommand(q=Q, gripper=[0.08, 0.08], reached=[True, False], limited=True),
    Event(kind="handover_end", detail={"succeeded": True, "duration_s": 4.2, "object": "book"}),
    ServiceStats(service="ik", counters={"received": 10, "published": 9}),
    FrankaStream(detail={"arm": "left", "state": "stopped", "watchdog_stops": 1}),
    FrankaConnection(detail={"arm": "right", "host": "172.16.1.2", "connected": False, "error": "NetworkException"}),
    FrankaFault(detail={"arm": "left", "error": "the arm is a panda, but robot.model is fr3"}),
    HandoverStart(detail={"index": 3, "object": "stool", "grip_width_m": 0.3, "shape": "box", "depth_m": 0.3,
                          "width_m": 0.3, "height_m": 0.3, "controller": "baseline", "trial": "P01-2"}),
    TrialRequest(detail={"trial": "P01-2", "object": "stool", "controller": "baseline"}),
    ReceiverHands(left=[0.9, -0.2, 1.1], right=[0.9, 0.2, 1.1], height_m=1.8, stand=[0.95, 0.0]),
    HandoverStart(detail={"index": 0, "object": "book", "grip_width_m": 0.24, "shape": "box",
                          "depth_m": 0.17, "width_m": 0.24, "height_m": 0.04}),
    HandoverEnd(detail={"index": 0, "object": "book", "outcome": "succeeded", "succeeded": True,
                        "dropped": False, "duration_s": 4.2, "robot_hold_width_error_max_m": 0.001,
                        "robot_hold_width_error_mean_m": 0.0005, "hand_speed_max_mps": 0.3}),
]


@pytest.mark.parametrize("message", EXAMPLES, ids=lambda m: type(m).__name__)
def test_round_trip_through_msgpack(message):
    assert decode(type(message), encode(message)) == message


def test_every_message_type_has_an_example():
    assert {type(m) for m in EXAMPLES} == set(MESSAGE_TYPES)


def test_any_msgpack_library_reads_the_wire_format():
    wire = msgpack.unpackb(encode(EXAMPLES[2]))
    assert wire["v"] == 1 and len(wire["q"]) == 14
    assert wire["hands"]["left"] == [0.5, 0.2, 1.0]
    assert wire["object"]["quat_wxyz"] == [1.0, 0.0, 0.0, 0.0]


def test_keys_map_to_their_message_types():
    assert topic_key("cell0", RobotState) == "handover/cell0/robot/state"
    assert topic_key("lab-2", ServiceStats, "ik") == "handover/lab-2/stats/ik"
    for message in EXAMPLES:
        suffix = {"Event": "fault", "ServiceStats": "ik"}.get(type(message).__name__)
        assert message_type_for_key(topic_key("cell0", type(message), suffix)) is type(message)


def test_unknown_key_lists_the_known_topics():
    with pytest.raises(ContractError, match="known: .*mocap/receiver"):
        message_type_for_key("handover/cell0/robot/teleport")


@pytest.mark.parametrize("bad", ["cell/0", "*", "", "a" * 65])
def test_cell_names_are_single_plain_chunks(bad):
    with pytest.raises(ContractError, match="invalid cell name"):
        topic_key(bad, RobotState)


def _wire(message) -> dict:
    return msgpack.unpackb(encode(message))


@pytest.mark.parametrize(("version", "expected"), [(2, "version 2"), (None, "version None"), ("1", "version '1'")])
def test_wrong_version_is_rejected(version, expected):
    wire = _wire(EXAMPLES[0])
    wire["v"] = version
    with pytest.raises(ContractError, match=f"unsupported schema {expected}; this build speaks v1"):
        decode(ReceiverHands, msgpack.packb(wire))


def test_missing_version_is_rejected():
    wire = _wire(EXAMPLES[0])
    del wire["v"]
    with pytest.raises(ContractError, match="unsupported schema version None"):
        decode(ReceiverHands, msgpack.packb(wire))


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_numbers_are_rejected(value):
    wire = _wire(EXAMPLES[5])
    wire["q"][3] = value
    with pytest.raises(ContractError, match=r"field 'q\[3\]': must be finite"):
        decode(RobotCommand, msgpack.packb(wire))


def test_wrong_shape_is_rejected():
    wire = _wire(EXAMPLES[5])
    wire["q"] = wire["q"][:13]
    with pytest.raises(ContractError, match="field 'q': expected 14 numbers, got 13"):
        decode(RobotCommand, msgpack.packb(wire))


def test_missing_required_field_names_it():
    wire = _wire(EXAMPLES[3])
    del wire["phase"]
    with pytest.raises(ContractError, match="missing required field 'phase'"):
        decode(HandsPlan, msgpack.packb(wire))


def test_probabilities_must_sum_to_one():
    wire = _wire(EXAMPLES[3])
    wire["phase"] = [0.5, 0.5, 0.5]
    with pytest.raises(ContractError, match="sum to 1.5"):
        decode(HandsPlan, msgpack.packb(wire))


def test_gripper_opening_is_bounded():
    with pytest.raises(ContractError, match="gripper"):
        RobotCommand(q=Q, gripper=[0.2, 0.0])


def test_unknown_fields_are_ignored_for_forward_compatibility():
    wire = _wire(EXAMPLES[0])
    wire["confidence"] = 0.9
    assert decode(ReceiverHands, msgpack.packb(wire)) == EXAMPLES[0]


def test_booleans_are_not_numbers():
    wire = _wire(EXAMPLES[0])
    wire["left"] = [True, 0.0, 1.0]
    with pytest.raises(ContractError, match="expected a number, got bool"):
        decode(ReceiverHands, msgpack.packb(wire))


def test_non_map_and_garbage_payloads_are_rejected():
    with pytest.raises(ContractError, match="must be a msgpack map"):
        decode(RobotState, msgpack.packb([1, 2, 3]))
    with pytest.raises(ContractError, match="not valid msgpack"):
        decode(RobotState, b"\xc1\xc1")
    with pytest.raises(ContractError, match="not valid msgpack"):
        decode(RobotState, encode(EXAMPLES[2])[:-3])


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=512))
def test_random_bytes_raise_only_contract_errors(data):
    for message_type in MESSAGE_TYPES:
        try:
            decode(message_type, data)
        except ContractError:
            pass


msgpack_values = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**63), 2**64 - 1) | st.floats() | st.text(max_size=8)
    | st.binary(max_size=8),
    lambda children: st.lists(children, max_size=16) | st.dictionaries(st.text(max_size=8), children, max_size=8),
    max_leaves=30,
)


@settings(max_examples=300, deadline=None)
@given(
    index=st.integers(0, len(EXAMPLES) - 1),
    field=st.integers(0, 20),
    value=msgpack_values,
)
def test_mutated_valid_messages_raise_only_contract_errors(index, field, value):
    message = EXAMPLES[index]
    wire = _wire(message)
    keys = sorted(wire)
    wire[keys[field % len(keys)]] = value
    try:
        decoded = decode(type(message), msgpack.packb(wire, use_bin_type=True))
    except ContractError:
        return
    assert decode(type(message), encode(decoded)) == decoded


@settings(max_examples=200, deadline=None)
@given(st.binary(min_size=1, max_size=64), st.integers(0, 400))
def test_truncated_and_spliced_bytes_raise_only_contract_errors(noise, cut):
    data = encode(EXAMPLES[2])
    spliced = data[: cut % len(data)] + noise
    try:
        decode_for_key("handover/cell0/robot/state", spliced)
    except ContractError:
        pass


def test_handover_events_are_typed_events_on_their_own_keys_and_stay_plain_maps():
    start, end = EXAMPLES[-2], EXAMPLES[-1]
    assert message_type_for_key("handover/cell0/event/handover_start") is HandoverStart
    assert isinstance(decode_for_key("handover/cell0/event/handover_end", encode(end)), HandoverEnd)
    wire = msgpack.unpackb(encode(start))  # what an external tool reads: detail.* as before
    assert wire["kind"] == "handover_start" and wire["detail"]["depth_m"] == 0.17
    generic = decode(Event, encode(end))  # an old reader of event/* still understands it
    assert generic.detail["outcome"] == "succeeded" and "released_at_s" not in generic.detail


def test_handover_events_refuse_a_wrong_kind_or_a_missing_detail():
    start = EXAMPLES[-2]
    with pytest.raises(ContractError, match="kind must be 'handover_start'"):
        HandoverStart(kind="handover_end", detail=start.detail)
    wire = start.to_wire()
    del wire["detail"]["depth_m"]
    with pytest.raises(ContractError, match="depth_m"):
        HandoverStart.from_wire(wire)
    wire = start.to_wire()
    wire["detail"]["grip_width_m"] = float("nan")
    with pytest.raises(ContractError, match="grip_width_m"):
        HandoverStart.from_wire(wire)


@pytest.mark.parametrize("message", EXAMPLES, ids=lambda m: type(m).__name__)
def test_encoding_in_c_makes_the_bytes_of_the_wire_map(message):
    """``encode`` packs in C (``encoding_view``) what ``to_wire`` maps: unset optional fields
    left out, nested records as maps, tuples as arrays, byte for byte."""
    stamped = dataclasses.replace(message, seq=3, trace=(("hsmm", 1.5, 1.75),))
    for record in (message, stamped):
        assert encode(record) == msgpack.packb(record.to_wire(), use_bin_type=True)
