"""Decoding cost of the contract: our msgpack + validation vs msgspec typed structs.

DESIGN.md suggests msgspec (C-level typed decoding) is worth measuring against
msgpack plus hand-written validation. Both decode the same RobotState bytes;
msgspec's struct checks types and shapes-by-annotation but not finiteness or
fixed lengths, so it does less. Writes bench/results/messages.json.
"""

from __future__ import annotations


import json
import time

import msgspec

from shared.contract import HandPair, ObjectPose, RobotState, decode, encode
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


def _time_per_call_us(function, data: bytes) -> float:
    started = time.perf_counter()
    for _ in range(REPEATS):
        function(data)
    return (time.perf_counter() - started) / REPEATS * 1e6


def main() -> None:
    message = RobotState(
        q=[0.1] * 14, hands=HandPair(left=[0.4, 0.2, 1.0], right=[0.4, -0.2, 1.0]), gripper=[0.0, 0.0],
        object=ObjectPose(position=[0.4, 0.0, 1.0], quat_wxyz=[1, 0, 0, 0]),
        held_by_robot=[True, True], held_by_receiver=[False, False], dropped=False,
    )
    data = encode(message)
    msgspec_decoder = msgspec.msgpack.Decoder(RobotStateStruct)
    assert msgspec_decoder.decode(data).q == list(message.q)
    ours_us = _time_per_call_us(lambda d: decode(RobotState, d), data)
    msgspec_us = _time_per_call_us(msgspec_decoder.decode, data)
    results = {
        "message": "RobotState", "bytes": len(data), "repeats": REPEATS,
        "decode_us": {"contract_msgpack_validated": round(ours_us, 2), "msgspec_struct": round(msgspec_us, 2)},
        "ratio_contract_over_msgspec": round(ours_us / msgspec_us, 1),
    }
    write_results("messages", results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
