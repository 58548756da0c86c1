"""Build NatNet packets: the client's requests, and server packets for fakes and tests.

The server-side builders write exactly the layouts documented in
:mod:`shared.mocap.natnet` and :mod:`shared.mocap.natnet_modeldef`, so code
downstream of the client (and a fake Motive for integration tests) can produce
realistic traffic without a Motive licence.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TypeVar

from shared.mocap.natnet import (
    NAT_CONNECT,
    NAT_FRAMEOFDATA,
    NAT_KEEPALIVE,
    NAT_MODELDEF,
    NAT_REQUEST_MODELDEF,
    NAT_SERVERINFO,
    SERVER_NAME_BYTES,
    AnalogDevice,
    Asset,
    FrameOfData,
    LabeledMarker,
    MarkerSet,
    NatNetVersion,
    RigidBody,
    ServerInfo,
    Skeleton,
)
from shared.mocap.natnet_bytes import ByteWriter
from shared.mocap.natnet_modeldef import (
    DATASET_MARKER_SET,
    DATASET_RIGID_BODY,
    DATASET_SKELETON,
    ModelDefinitions,
    RigidBodyDescription,
)

T = TypeVar("T")
CONNECT_PAYLOAD_BYTES = 271  # as NaturalPoint's 4.x sample: name, zeros, version at 265, NUL


def build_packet(message_id: int, payload: bytes = b"") -> bytes:
    """Prefix ``payload`` with the uint16 message id and uint16 byte count."""
    writer = ByteWriter()
    writer.pack("HH", message_id, len(payload))
    writer.raw(payload)
    return writer.getvalue()


def build_connect(requested: NatNetVersion, client_name: str = "handover") -> bytes:
    """NAT_CONNECT asking for bitstream ``requested`` (4.x servers honour it; 3.x ignore it)."""
    payload = bytearray(CONNECT_PAYLOAD_BYTES)
    name = client_name.encode("utf-8")[:255]
    payload[: len(name)] = name
    payload[265:269] = bytes([requested.major, requested.minor, requested.build, requested.revision])
    return build_packet(NAT_CONNECT, bytes(payload))


def build_keepalive() -> bytes:
    return build_packet(NAT_KEEPALIVE)


def build_request_modeldef() -> bytes:
    return build_packet(NAT_REQUEST_MODELDEF)


def build_server_info(info: ServerInfo) -> bytes:
    """NAT_SERVERINFO; the server description tail is written when ``data_port`` is set."""
    writer = ByteWriter()
    writer.raw(info.app_name.encode("utf-8")[: SERVER_NAME_BYTES - 1].ljust(SERVER_NAME_BYTES, b"\0"))
    writer.pack("4B", *info.app_version)
    version = info.natnet_version
    writer.pack("4B", version.major, version.minor, version.build, version.revision)
    if info.data_port is not None:
        group = [int(part) for part in (info.multicast_group or "0.0.0.0").split(".")]
        writer.pack("QHB4B", info.high_res_clock_hz or 0, info.data_port, int(bool(info.is_multicast)), *group)
    return build_packet(NAT_SERVERINFO, writer.getvalue())


def _section(
    writer: ByteWriter, version: NatNetVersion, items: Sequence[T], write_item: Callable[[ByteWriter, T], None]
) -> None:
    body = ByteWriter()
    for item in items:
        write_item(body, item)
    writer.pack("i", len(items))
    if version.has_section_sizes:
        writer.pack("i", len(body.getvalue()))
    writer.raw(body.getvalue())


def _rigid_body(writer: ByteWriter, body: RigidBody) -> None:
    writer.pack("i7ffh", body.id, *body.position_m, *body.orientation_xyzw, body.mean_error_m, body.params)


def _labeled_marker(writer: ByteWriter, marker: LabeledMarker) -> None:
    writer.pack("i4fhf", marker.id, *marker.position_m, marker.size_m, marker.params, marker.residual_m)


def _positions(writer: ByteWriter, positions: Sequence[tuple[float, float, float]]) -> None:
    writer.pack("i", len(positions))
    for position in positions:
        writer.pack("3f", *position)


def _marker_set(writer: ByteWriter, marker_set: MarkerSet) -> None:
    writer.cstring(marker_set.name)
    _positions(writer, marker_set.positions_m)


def _skeleton(writer: ByteWriter, skeleton: Skeleton) -> None:
    writer.pack("ii", skeleton.id, len(skeleton.rigid_bodies))
    for body in skeleton.rigid_bodies:
        _rigid_body(writer, body)


def _asset(writer: ByteWriter, asset: Asset) -> None:
    writer.pack("ii", asset.id, len(asset.rigid_bodies))
    for body in asset.rigid_bodies:
        _rigid_body(writer, body)
    writer.pack("i", len(asset.markers))
    for marker in asset.markers:
        _labeled_marker(writer, marker)


def _analog_device(writer: ByteWriter, device: AnalogDevice) -> None:
    writer.pack("ii", device.id, len(device.channels))
    for channel in device.channels:
        writer.pack(f"i{len(channel)}f", len(channel), *channel)


def build_frame_of_data(frame: FrameOfData, version: NatNetVersion) -> bytes:
    """NAT_FRAMEOFDATA for ``frame`` in bitstream ``version`` (assets are dropped before 4.1)."""
    version.check_supported()
    writer = ByteWriter()
    writer.pack("i", frame.frame_number)
    _section(writer, version, frame.marker_sets, _marker_set)
    _section(writer, version, frame.unlabeled_markers_m, lambda w, p: w.pack("3f", *p))
    _section(writer, version, frame.rigid_bodies, _rigid_body)
    _section(writer, version, frame.skeletons, _skeleton)
    if version.has_assets:
        _section(writer, version, frame.assets, _asset)
    _section(writer, version, frame.labeled_markers, _labeled_marker)
    _section(writer, version, frame.force_plates, _analog_device)
    _section(writer, version, frame.devices, _analog_device)
    timing = frame.timing
    writer.pack(
        "IIdQQQ",
        timing.timecode,
        timing.timecode_subframe,
        timing.timestamp_s,
        timing.camera_mid_exposure_ticks,
        timing.data_received_ticks,
        timing.transmit_ticks,
    )
    if version.has_precision_timestamp:
        writer.pack("II", timing.precision_timestamp_s, timing.precision_timestamp_fraction)
    writer.pack("hi", timing.params, 0)
    return build_packet(NAT_FRAMEOFDATA, writer.getvalue())


def _rigid_body_description(writer: ByteWriter, body: RigidBodyDescription, version: NatNetVersion) -> None:
    writer.cstring(body.name)
    writer.pack("ii3f", body.id, body.parent_id, *body.offset_m)
    writer.pack("i", len(body.marker_offsets_m))
    for offset in body.marker_offsets_m:
        writer.pack("3f", *offset)
    writer.pack(f"{len(body.marker_active_labels)}i", *body.marker_active_labels)
    if version.has_marker_names:
        names = body.marker_names or tuple(f"Marker{i + 1}" for i in range(len(body.marker_offsets_m)))
        for name in names:
            writer.cstring(name)


def build_model_def(definitions: ModelDefinitions, version: NatNetVersion) -> bytes:
    """NAT_MODELDEF with the marker sets, rigid bodies and skeletons of ``definitions``."""
    version.check_supported()
    datasets: list[tuple[int, bytes]] = []
    for marker_set in definitions.marker_sets:
        w = ByteWriter()
        w.cstring(marker_set.name)
        w.pack("i", len(marker_set.marker_names))
        for name in marker_set.marker_names:
            w.cstring(name)
        datasets.append((DATASET_MARKER_SET, w.getvalue()))
    for body in definitions.rigid_bodies:
        w = ByteWriter()
        _rigid_body_description(w, body, version)
        datasets.append((DATASET_RIGID_BODY, w.getvalue()))
    for skeleton in definitions.skeletons:
        w = ByteWriter()
        w.cstring(skeleton.name)
        w.pack("ii", skeleton.id, len(skeleton.bones))
        for bone in skeleton.bones:
            _rigid_body_description(w, bone, version)
        datasets.append((DATASET_SKELETON, w.getvalue()))
    writer = ByteWriter()
    writer.pack("i", len(datasets))
    for dataset_type, body_bytes in datasets:
        writer.pack("i", dataset_type)
        if version.has_section_sizes:
            writer.pack("i", len(body_bytes))
        writer.raw(body_bytes)
    return build_packet(NAT_MODELDEF, writer.getvalue())
