"""NatNet parsing against packets written byte by byte here, independent of the builder."""

from __future__ import annotations

import struct
from collections.abc import Callable

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.errors import HandoverError
from shared.mocap.errors import NatNetProtocolError
from shared.mocap.natnet import (
    NAT_FRAMEOFDATA,
    NAT_MODELDEF,
    NAT_SERVERINFO,
    NatNetVersion,
    parse_frame_of_data,
    parse_header,
    parse_server_info,
)
from shared.mocap.natnet_modeldef import parse_model_def

V31 = NatNetVersion(3, 1)
V40 = NatNetVersion(4, 0)
V41 = NatNetVersion(4, 1)


def counted(count: int, content: bytes, sized: bool) -> bytes:
    """int32 count, then (NatNet 4.1+) int32 byte count, then the items."""
    return struct.pack("<i", count) + (struct.pack("<i", len(content)) if sized else b"") + content


def rigid_body_bytes(body_id: int, xyz: tuple[float, float, float], valid: bool) -> bytes:
    return (
        struct.pack("<i", body_id)
        + struct.pack("<3f", *xyz)
        + struct.pack("<4f", 0.0, 0.0, 0.0, 1.0)  # qx qy qz qw
        + struct.pack("<f", 0.0005)  # mean marker error [m]
        + struct.pack("<h", 1 if valid else 0)  # params, bit 0 tracking valid
    )


def frame_payload(version: NatNetVersion) -> bytes:
    """A frame with one of every section, laid out as Motive sends it."""
    sized = version >= V41
    out = struct.pack("<i", 4242)  # frame number
    marker_set = b"hands\x00" + struct.pack("<i", 2) + struct.pack("<6f", 1, 2, 3, 4, 5, 6)
    out += counted(1, marker_set, sized)
    out += counted(1, struct.pack("<3f", 0.1, 0.2, 0.3), sized)  # legacy unlabeled markers
    bodies = rigid_body_bytes(1, (0.5, 1.1, 0.25), True) + rigid_body_bytes(2, (0.5, 1.1, -0.25), False)
    out += counted(2, bodies, sized)
    skeleton = struct.pack("<ii", 7, 1) + rigid_body_bytes(65537, (0.0, 1.0, 0.0), True)
    out += counted(1, skeleton, sized)
    if sized:  # assets: id, 1 rigid body, 1 marker
        asset_marker = struct.pack("<i3ffhf", 9, 0.0, 0.0, 0.0, 0.014, 0, 0.0001)
        asset = struct.pack("<ii", 3, 1) + rigid_body_bytes(30, (1.0, 1.0, 1.0), True)
        asset += struct.pack("<i", 1) + asset_marker
        out += counted(1, asset, sized)
    labeled = struct.pack("<i", 0x00010002) + struct.pack("<3f", 0.4, 1.2, 0.1)
    labeled += struct.pack("<f", 0.014) + struct.pack("<h", 0x04) + struct.pack("<f", 0.0002)
    out += counted(1, labeled, sized)
    plate = struct.pack("<ii", 5, 2) + struct.pack("<i2f", 2, 10.0, 11.0) + struct.pack("<i", 0)
    out += counted(1, plate, sized)
    device = struct.pack("<ii", 6, 1) + struct.pack("<i1f", 1, -1.5)
    out += counted(1, device, sized)
    out += struct.pack("<II", 0x01020304, 5)  # timecode, subframe
    out += struct.pack("<d", 12.5)  # timestamp [s]
    out += struct.pack("<QQQ", 1000, 1100, 1200)  # mid-exposure, received, transmit ticks
    if sized:
        out += struct.pack("<II", 1_700_000_000, 123)  # precision timestamp
    out += struct.pack("<h", 0x02)  # params: tracked models changed
    out += struct.pack("<i", 0)  # end-of-data tag
    return out


def packet(message_id: int, payload: bytes) -> bytes:
    return struct.pack("<HH", message_id, len(payload)) + payload


@pytest.mark.parametrize("version", [NatNetVersion(3, 0), V31, V40, V41, NatNetVersion(4, 2)])
def test_frame_of_data_fields(version: NatNetVersion) -> None:
    message_id, payload = parse_header(packet(NAT_FRAMEOFDATA, frame_payload(version)))
    assert message_id == NAT_FRAMEOFDATA
    frame = parse_frame_of_data(payload, version)
    assert frame.frame_number == 4242
    assert frame.marker_sets[0].name == "hands"
    assert frame.marker_sets[0].positions_m == ((1, 2, 3), (4, 5, 6))
    assert frame.unlabeled_markers_m[0] == pytest.approx((0.1, 0.2, 0.3))
    first, second = frame.rigid_bodies
    assert first.id == 1 and first.tracking_valid and first.position_m == pytest.approx((0.5, 1.1, 0.25))
    assert first.orientation_xyzw == (0.0, 0.0, 0.0, 1.0)
    assert not second.tracking_valid
    assert frame.skeletons[0].id == 7 and frame.skeletons[0].rigid_bodies[0].id == 65537
    assert len(frame.assets) == (1 if version >= V41 else 0)
    marker = frame.labeled_markers[0]
    assert marker.id == 0x00010002 and marker.size_m == pytest.approx(0.014) and marker.params == 4
    assert frame.force_plates[0].channels == ((10.0, 11.0), ())
    assert frame.devices[0].channels == ((-1.5,),)
    assert frame.timing.timestamp_s == 12.5 and frame.timing.transmit_ticks == 1200
    assert frame.timing.tracked_models_changed and not frame.timing.is_recording
    assert frame.timing.precision_timestamp_s == (1_700_000_000 if version >= V41 else 0)
    assert frame.rigid_body(2) is second and frame.rigid_body(99) is None


def test_wrong_section_size_is_detected() -> None:
    payload = bytearray(frame_payload(V41))
    payload[8:12] = struct.pack("<i", 999)  # marker set section byte count
    with pytest.raises(NatNetProtocolError, match="marker sets declares 999"):
        parse_frame_of_data(bytes(payload), V41)


def test_version_mismatch_is_detected_not_misread() -> None:
    with pytest.raises(NatNetProtocolError):
        parse_frame_of_data(frame_payload(V31), V41)
    with pytest.raises(NatNetProtocolError, match="supported"):
        parse_frame_of_data(frame_payload(V31), NatNetVersion(2, 10))


def test_nonzero_end_tag_and_trailing_bytes_raise() -> None:
    payload = frame_payload(V40)
    with pytest.raises(NatNetProtocolError, match="end-of-data"):
        parse_frame_of_data(payload[:-4] + struct.pack("<i", 7), V40)
    with pytest.raises(NatNetProtocolError, match="unexpected bytes"):
        parse_frame_of_data(payload + b"\x00", V40)


def test_header_rejects_short_datagram() -> None:
    with pytest.raises(NatNetProtocolError, match="declares 100"):
        parse_header(struct.pack("<HH", NAT_FRAMEOFDATA, 100) + b"\x00" * 10)
    with pytest.raises(NatNetProtocolError):
        parse_header(b"\x07")


def test_server_info_full_and_legacy() -> None:
    name = b"Motive".ljust(256, b"\x00")
    versions = bytes([3, 1, 0, 0]) + bytes([4, 1, 0, 0])
    tail = struct.pack("<QHB", 10_000_000, 1511, 1) + bytes([239, 255, 42, 99])
    message_id, payload = parse_header(packet(NAT_SERVERINFO, name + versions + tail))
    assert message_id == NAT_SERVERINFO
    info = parse_server_info(payload)
    assert info.app_name == "Motive" and info.app_version == (3, 1, 0, 0)
    assert info.natnet_version == V41
    assert (info.high_res_clock_hz, info.data_port, info.is_multicast) == (10_000_000, 1511, True)
    assert info.multicast_group == "239.255.42.99"
    legacy = parse_server_info(name + bytes([2, 2, 0, 0, 3, 0, 0, 0]))
    assert legacy.natnet_version == NatNetVersion(3, 0) and legacy.data_port is None
    with pytest.raises(NatNetProtocolError, match="truncated"):
        parse_server_info(name[:100])


def rigid_body_description(name: str, body_id: int, version: NatNetVersion) -> bytes:
    out = name.encode() + b"\x00" + struct.pack("<ii3f", body_id, -1, 0.0, 0.0, 0.0)
    out += struct.pack("<i", 2) + struct.pack("<6f", 0.01, 0, 0, -0.01, 0, 0)  # 2 marker offsets
    out += struct.pack("<2i", 0, 0)  # active labels
    if version >= V40:
        out += b"M1\x00M2\x00"
    return out


def modeldef_payload(version: NatNetVersion) -> bytes:
    sized = version >= V41
    datasets = [
        (0, b"hands\x00" + struct.pack("<i", 1) + b"m\x00"),
        (1, rigid_body_description("receiver_left_hand", 11, version)),
        (1, rigid_body_description("receiver_right_hand", 12, version)),
        (5, b"cam1\x00" + struct.pack("<7f", 0, 2, 0, 0, 0, 0, 1)),  # camera, read through
        (2, b"giver\x00" + struct.pack("<ii", 3, 1) + rigid_body_description("Hip", 65537, version)),
    ]
    out = struct.pack("<i", len(datasets))
    for kind, body in datasets:
        out += struct.pack("<i", kind) + (struct.pack("<i", len(body)) if sized else b"") + body
    return out


@pytest.mark.parametrize("version", [V31, V40, V41])
def test_model_def_names_to_ids(version: NatNetVersion) -> None:
    message_id, payload = parse_header(packet(NAT_MODELDEF, modeldef_payload(version)))
    assert message_id == NAT_MODELDEF
    models = parse_model_def(payload, version)
    assert models.rigid_body_ids() == {"receiver_left_hand": 11, "receiver_right_hand": 12}
    assert models.marker_sets[0].marker_names == ("m",)
    assert models.skeletons[0].bones[0].name == "Hip"
    assert models.rigid_bodies[0].marker_names == (("M1", "M2") if version >= V40 else ())
    assert models.skipped_count == 1


def test_model_def_unknown_type_needs_a_size() -> None:
    payload = struct.pack("<ii", 1, 42) + b"\x00" * 8
    with pytest.raises(NatNetProtocolError, match="unknown dataset type 42"):
        parse_model_def(payload, V40)
    skipped = parse_model_def(struct.pack("<iii", 1, 42, 3) + b"abc", V41)
    assert skipped.skipped_count == 1


Parser = Callable[[bytes, NatNetVersion], object]
PAYLOADS: list[tuple[bytes, NatNetVersion, Parser]] = [
    (frame_payload(V31), V31, parse_frame_of_data),
    (frame_payload(V41), V41, parse_frame_of_data),
    (modeldef_payload(V40), V40, parse_model_def),
    (modeldef_payload(V41), V41, parse_model_def),
]


@pytest.mark.parametrize("payload,version,parse", PAYLOADS)
def test_every_truncation_raises_protocol_error(payload: bytes, version: NatNetVersion, parse: Parser) -> None:
    for length in range(len(payload)):
        with pytest.raises(NatNetProtocolError):
            parse(payload[:length], version)


@settings(max_examples=300, deadline=None)
@given(data=st.binary(max_size=400), version=st.sampled_from([V31, V40, V41]))
def test_random_bytes_never_escape_the_error_tree(data: bytes, version: NatNetVersion) -> None:
    for parse in (parse_frame_of_data, parse_model_def):
        try:
            parse(data, version)
        except HandoverError:
            pass
    try:
        parse_server_info(parse_header(data)[1])
    except HandoverError:
        pass


@settings(max_examples=200, deadline=None)
@given(
    base=st.sampled_from(PAYLOADS),
    index=st.integers(min_value=0),
    value=st.integers(min_value=0, max_value=255),
)
def test_corrupted_bytes_never_escape_the_error_tree(
    base: tuple[bytes, NatNetVersion, Parser], index: int, value: int
) -> None:
    payload, version, parse = base
    corrupted = bytearray(payload)
    corrupted[index % len(corrupted)] = value
    try:
        parse(bytes(corrupted), version)
    except HandoverError:
        pass
