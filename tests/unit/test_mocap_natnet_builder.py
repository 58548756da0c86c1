"""The packet builder writes exactly what Motive sends (hand-written bytes round trip)."""

from __future__ import annotations

import pytest

from shared.mocap.natnet import (
    NAT_CONNECT,
    NatNetVersion,
    ServerInfo,
    parse_frame_of_data,
    parse_header,
    parse_server_info,
)
from shared.mocap.natnet_builder import build_connect, build_frame_of_data, build_model_def, build_server_info
from shared.mocap.natnet_modeldef import ModelDefinitions, parse_model_def
from tests.unit.test_mocap_natnet import frame_payload, modeldef_payload, packet

VERSIONS = [NatNetVersion(3, 1), NatNetVersion(4, 0), NatNetVersion(4, 1)]


@pytest.mark.parametrize("version", VERSIONS)
def test_frame_builder_reproduces_motive_bytes(version: NatNetVersion) -> None:
    original = packet(7, frame_payload(version))
    frame = parse_frame_of_data(parse_header(original)[1], version)
    assert build_frame_of_data(frame, version) == original


@pytest.mark.parametrize("version", VERSIONS)
def test_model_def_builder_round_trip(version: NatNetVersion) -> None:
    parsed = parse_model_def(parse_header(packet(5, modeldef_payload(version)))[1], version)
    kept = ModelDefinitions(parsed.marker_sets, parsed.rigid_bodies, parsed.skeletons)
    rebuilt = parse_model_def(parse_header(build_model_def(kept, version))[1], version)
    assert rebuilt == kept


def test_server_info_round_trip() -> None:
    info = ServerInfo("Motive", (3, 1, 0, 0), NatNetVersion(4, 1), 10_000_000, 1511, False, "239.255.42.99")
    assert parse_server_info(parse_header(build_server_info(info))[1]) == info


def test_connect_carries_the_requested_version() -> None:
    message_id, payload = parse_header(build_connect(NatNetVersion(4, 1)))
    assert message_id == NAT_CONNECT and len(payload) == 271
    assert payload[265:269] == bytes([4, 1, 0, 0])
