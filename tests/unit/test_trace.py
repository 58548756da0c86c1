"""The latency trace: its contract field, both decoding paths, and the per-stage statistics."""

from __future__ import annotations

import math
import re

import msgpack
import numpy as np
import pytest

from shared.contract import GripPlan, RobotCommand, decode, encode
from shared.contract.fields import StageTimes
from shared.contract.trace import stage_latencies
from shared.contract.typed import decode_typed
from shared.errors import ContractError

Q = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8] * 2
TRACE = (("hsmm", 100.001, 100.002), ("grip", 100.003, 100.0032), ("ik", 100.004, 100.0045))


def test_trace_round_trips_through_both_decoding_paths() -> None:
    command = RobotCommand(q=Q, gripper=[0.0, 0.0], origin=100.0, trace=TRACE)
    data = encode(command)
    assert msgpack.unpackb(data)["trace"][1] == ["grip", 100.003, 100.0032]  # plain arrays on the wire
    assert decode(RobotCommand, data) == command
    assert decode_typed(RobotCommand, data) == command
    assert RobotCommand.from_wire(msgpack.unpackb(data)) == command
    assert "trace" not in msgpack.unpackb(encode(RobotCommand(q=Q, gripper=[0.0, 0.0])))  # optional


@pytest.mark.parametrize(
    ("trace", "message"),
    [
        ([["ik", 1.0, math.nan]], r"trace\[0\]\[2\]'"),
        ([["ik", 1.0]], r"expected \[stage, received_s, published_s\]"),
        ([["x" * 33, 1.0, 2.0]], "longer than 32"),
        ([["ik", 1.0, 2.0]] * 17, "at most 16"),
        ([[3, 1.0, 2.0]], "expected a string"),
    ],
)
def test_bad_traces_are_refused_by_both_paths(trace: list, message: str) -> None:
    wire = msgpack.unpackb(encode(GripPlan(left=[0.5, 0.2, 1.0], right=[0.5, -0.2, 1.0], grip=[0, 0.4, 0], status="qp")))
    data = msgpack.packb({**wire, "trace": trace})
    assert decode_typed(GripPlan, data) is None
    with pytest.raises(ContractError, match=message):
        decode(GripPlan, data)


def test_stage_latencies_split_the_time_since_the_frame_by_stage() -> None:
    commands = [RobotCommand(q=Q, gripper=[0.0, 0.0], origin=100.0, trace=TRACE) for _ in range(3)]
    stages = stage_latencies(commands + [RobotCommand(q=Q, gripper=[0.0, 0.0])])  # untraced ones are skipped
    assert list(stages) == ["hsmm", "grip", "ik"]
    assert stages["hsmm"]["count"] == 3
    assert stages["hsmm"]["in_ms"]["p50"] == pytest.approx(1.0)  # frame -> hsmm receive
    assert stages["grip"]["in_ms"]["p50"] == pytest.approx(1.0)  # hsmm publish -> grip receive
    assert stages["grip"]["stage_ms"]["p99"] == pytest.approx(0.2)
    assert stages["ik"]["since_origin_ms"]["p50"] == pytest.approx(4.5)
    assert stage_latencies([]) == {}


@pytest.mark.parametrize("trace", [
    (("hsmm", 1.5, 1.75),), [["grip", 2, 3]], [("ik", np.float64(1.0), 2.0)], (), [("a" * 32, 0.0, 1e12)],
    [("a" * 33, 1.0, 2.0)], [("ik", math.nan, 2.0)], [("ik", True, 2.0)], [(1, 2.0, 3.0)], [("ik", 1.0)],
    [("ik", -1.0, 2.0)], [("ik", 1.0, 2e12)], [("a", 1.0, 2.0)] * 17, "abc", None, [["ik", "1.0", 2.0]],
], ids=repr)
def test_a_trace_is_checked_in_c_as_the_reference_rows_check_it(trace):
    """StageTimes checks in C first; it accepts exactly what the row-by-row checks accept,
    with the same canonical rows, and what it refuses they refuse with the field named."""
    spec = StageTimes()
    try:
        expected = spec.check_rows("trace", trace)
    except ContractError as error:
        with pytest.raises(ContractError, match=re.escape(str(error))):
            spec.check("trace", trace)
    else:
        assert spec.check("trace", trace) == expected
