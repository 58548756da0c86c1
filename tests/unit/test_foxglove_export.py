"""``handover export --foxglove``: read back with the mcap library, schemas, encodings, counts, poses."""

from __future__ import annotations

import json
import struct
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader

from services.cli.app import main
from shared.contract import RobotState, decode_for_key
from shared.recording import LoggedSample, McapLog
from shared.recording.reading import load_recording

GOLDEN = Path(__file__).resolve().parents[1] / "golden" / "hsmm-clothes.mcap"


def _protobuf_fields(data: bytes) -> list[tuple[int, object]]:
    """(field number, value) of one protobuf message: varints as int, length-delimited as bytes,
    64-bit as float (doubles are all the view uses)."""
    fields, i = [], 0
    while i < len(data):
        key, i = _varint(data, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(data, i)
        elif wire == 1:
            value, i = struct.unpack_from("<d", data, i)[0], i + 8
        elif wire == 2:
            length, i = _varint(data, i)
            value, i = data[i:i + length], i + length
        elif wire == 5:
            value, i = struct.unpack_from("<f", data, i)[0], i + 4
        else:
            raise AssertionError(f"unexpected protobuf wire type {wire}")
        fields.append((number, value))
    return fields


def _varint(data: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if not byte & 0x80:
            return value, i


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> tuple[Path, Path]:
    """The golden recording plus one invalid payload, exported through the command line."""
    recording = load_recording(GOLDEN)
    source = tmp_path_factory.mktemp("export") / "with-invalid.mcap"
    log = McapLog(source)
    for name, metadata in recording.metadata.items():
        log.write_metadata(name, metadata)
    for sample in recording.samples:
        log.write(sample)
    log.write(LoggedSample("handover/demo/robot/state", recording.samples[-1].log_time_ns + 1, b"\xc1"))
    log.close()
    out = source.parent / "foxglove.mcap"
    assert main(["export", str(source), "--foxglove", str(out), "--json"]) == 0
    return source, out


def test_every_contract_key_is_a_json_channel_with_its_schema_and_the_view_uses_foxglove_types(exported, capsys):
    source, out = exported
    recorded = Counter(sample.key for sample in load_recording(GOLDEN).samples)
    with out.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        by_topic = {channel.topic: channel for channel in summary.channels.values()}
        counts = {by_topic_key: summary.statistics.channel_message_counts[channel.id]
                  for by_topic_key, channel in by_topic.items()}
        metadata = {record.name for record in reader.iter_metadata()}
    for key, count in recorded.items():
        channel = by_topic[key]
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "json" and schema.encoding == "jsonschema", key
        body = json.loads(schema.data)
        assert body["type"] == "object" and "origin" in body["properties"], key
        assert counts[key] == count, key  # the invalid robot/state is left out
    assert summary.schemas[by_topic["handover/demo/robot/state"].schema_id].name == "handover.RobotState"
    transforms = by_topic["handover/demo/view/transforms"]
    scene = by_topic["handover/demo/view/scene"]
    assert summary.schemas[transforms.schema_id].name == "foxglove.FrameTransforms"
    assert summary.schemas[scene.schema_id].name == "foxglove.SceneUpdate"
    states = recorded["handover/demo/robot/state"]
    assert counts["handover/demo/view/transforms"] == states
    assert counts["handover/demo/view/scene"] == (
        states + recorded["handover/demo/mocap/receiver"] + recorded["handover/demo/plan/grip"])
    assert {"handover/recording", "config/hsmm", "config/ik"} <= metadata


def test_the_tcp_frames_sit_where_the_robot_measured_its_hands(exported):
    source, out = exported
    states = [decode_for_key(s.key, s.data) for s in load_recording(GOLDEN).samples if s.key.endswith("robot/state")]
    with out.open("rb") as stream:
        frames = [message.data for _, channel, message in make_reader(stream).iter_messages(
            topics=["handover/demo/view/transforms"])]
    assert len(frames) == len(states)
    for state, data in zip(states[::20], frames[::20]):
        assert isinstance(state, RobotState)
        transforms = {}
        for number, item in _protobuf_fields(data):
            assert number == 1
            fields = dict(_protobuf_fields(item))  # 2 parent, 3 child, 4 translation
            transforms[fields[3].decode()] = dict(_protobuf_fields(fields[4]))
        assert len(transforms) == 2 * 10 + 1  # ten frames per arm, the object
        for side, measured in (("left", state.hands.left), ("right", state.hands.right)):
            translation = transforms[f"{side}_tcp"]
            # the robot model's forward kinematics against MuJoCo's measured TCP site (up to 0.2 mm
            # apart while the arms move): a wrong frame or joint order would be centimetres off
            assert [translation.get(1, 0.0), translation.get(2, 0.0), translation.get(3, 0.0)] == pytest.approx(
                measured, abs=1e-3)
        obj = transforms["object"]
        assert [obj.get(1, 0.0), obj.get(2, 0.0), obj.get(3, 0.0)] == pytest.approx(state.object.position, abs=1e-9)
