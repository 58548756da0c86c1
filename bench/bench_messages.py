"""Decoding and construction cost of the contract (p50, p99 per message).

Decoding: ``decode`` (the typed msgspec path generated from the field specs: finiteness,
lengths and bounds checked), the field-by-field reference path it falls back to, and a
hand-written msgspec struct that checks types only (no finiteness, no fixed lengths), all
on the same RobotState bytes. Construction (what every publisher pays per message, the
simulator at the control rate): a ``RobotState`` from lists of floats and its two nested
records, checked in C (``shared.contract.record.construction_check``) and by the field-by-field
checks it falls back to, the same values both ways. Encoding (what every publisher pays after
that): ``encode``, which packs the wire map in C (``shared.contract.record.encoding_view``),
beside ``msgpack.packb`` of ``to_wire``, the same bytes.
Writes bench/results/messages.json.
"""

from __future__ import annotations


import json
import time

import msgpack
import msgspec

import numpy as np

from shared.contract import HandPair, ObjectPose, RobotState, decode, encode
from shared.contract.codec import unpack_map
from common import write_results

REPEATS = 20_000


class HandsStruct(msgspec.Struct):
    left: list[float]
    right: list[float]


class PoseStruct(msgspec.Struct):
    position: list[float]
    quat_wxyz: list[float]


class RobotStateStruct(msgspec.Struct):
    v: int
    seq: int
    stamp: float
    origin: float
    q: list[float]
    hands: HandsStruct
    gripper: list[float]
    object: PoseStruct
    held_by_robot: list[bool] | None = None
    held_by_receiver: list[bool] | None = None
    dropped: bool | None = None


def _time_per_call_us(function, argument: object) -> dict[str, float]:
    samples = []
    for _ in range(REPEATS):
        started = time.perf_counter_ns()
        function(argument)
        samples.append(time.perf_counter_ns() - started)
    us = np.array(samples) / 1e3
    return {"p50": round(float(np.percentile(us, 50)), 2), "p99": round(float(np.percentile(us, 99)), 2)}


def _reference_decode(data: bytes) -> RobotState:
    return RobotState.from_wire(unpack_map(data))


def _construct(values: dict[str, object]) -> RobotState:
    return RobotState(**values)


def _construct_field_by_field(values: dict[str, object]) -> RobotState:
    """The same record checked only by the reference path (what construction ran before)."""
    state = object.__new__(RobotState)
    vars(state).update(values)
    state.check_each_field()
    return state


def _encode_through_to_wire(message: RobotState) -> bytes:
    """The bytes the way ``encode`` made them before it packed in C."""
    return msgpack.packb(message.to_wire(), use_bin_type=True)


def main() -> None:
    message = RobotState(
        q=[0.1] * 14, hands=HandPair(left=[0.4, 0.2, 1.0], right=[0.4, -0.2, 1.0]), gripper=[0.0, 0.0],
        object=ObjectPose(position=[0.4, 0.0, 1.0], quat_wxyz=[1, 0, 0, 0]),
        held_by_robot=[True, True], held_by_receiver=[False, False], dropped=False,
    )
    data = encode(message)
    msgspec_decoder = msgspec.msgpack.Decoder(RobotStateStruct)
    assert msgspec_decoder.decode(data).q == list(message.q)
    assert decode(RobotState, data) == _reference_decode(data) == message
    ours_us = _time_per_call_us(lambda d: decode(RobotState, d), data)
    reference_us = _time_per_call_us(_reference_decode, data)
    msgspec_us = _time_per_call_us(msgspec_decoder.decode, data)
    values = {name: (list(value) if isinstance(value, tuple) else value) for name, value in vars(message).items()}
    assert _construct(values) == _construct_field_by_field(values) == message
    construct_us = _time_per_call_us(_construct, values)
    construct_reference_us = _time_per_call_us(_construct_field_by_field, values)
    assert encode(message) == _encode_through_to_wire(message)
    encode_us = _time_per_call_us(encode, message)
    encode_reference_us = _time_per_call_us(_encode_through_to_wire, message)
    results = {
        "message": "RobotState", "bytes": len(data), "repeats": REPEATS,
        "decode_us": {"contract_typed_validated": ours_us, "contract_field_by_field": reference_us,
                      "msgspec_struct_types_only": msgspec_us},
        "ratio_contract_over_msgspec_p50": round(ours_us["p50"] / msgspec_us["p50"], 1),
        "construct_us": {"checked_in_c": construct_us, "field_by_field": construct_reference_us},
        "encode_us": {"in_c": encode_us, "to_wire_and_packb": encode_reference_us},
    }
    write_results("messages", results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
