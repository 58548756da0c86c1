"""NatNet (OptiTrack Motive) protocol: message ids, packet types and their parsers.

Supported bitstream versions: 3.0, 3.1, 4.0 and 4.1 (Motive 2.x-3.1); later 4.x
minors are read with the 4.1 layout, whose per-section byte counts are checked,
so a changed layout raises instead of being misread. All fields are
little-endian. A packet is ``uint16 message id, uint16 payload bytes, payload``.

NAT_FRAMEOFDATA payload, in order (``[4.1+]`` only from NatNet 4.1;
every section count is followed in 4.1+ by an int32 byte count of the section):

- int32 frame number
- marker sets: int32 count, each: cstring name, int32 n, n x 3 float32
- legacy unlabeled markers: int32 n, n x 3 float32
- rigid bodies: int32 count, each: int32 id, 3 float32 position, 4 float32
  orientation (qx, qy, qz, qw), float32 mean marker error, int16 params (bit 0: tracking valid)
- skeletons: int32 count, each: int32 id, int32 n rigid bodies (as above)
- [4.1+] assets: int32 count, each: int32 id, int32 n rigid bodies (as above),
  int32 n markers (as labeled markers)
- labeled markers: int32 count, each: int32 id, 3 float32 position, float32 size,
  int16 params, float32 residual
- force plates, then devices: int32 count, each: int32 id, int32 channels,
  per channel int32 n frames + n float32
- suffix: uint32 timecode, uint32 timecode subframe, float64 timestamp, uint64
  camera mid-exposure, uint64 data received, uint64 transmit (host ticks),
  [4.1+] uint32 precision timestamp seconds, uint32 fraction, int16 params
  (bit 0 recording, bit 1 tracked models changed), int32 end-of-data tag (0).

NAT_SERVERINFO payload (sSender_Server): char[256] application name, uint8[4]
application version, uint8[4] NatNet version, then (3.0+) uint64 clock
frequency [Hz], uint16 data port, uint8 multicast flag, uint8[4] multicast group.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from shared.mocap.errors import NatNetProtocolError
from shared.mocap.natnet_bytes import ByteReader, Vec3

NAT_CONNECT = 0
NAT_SERVERINFO = 1
NAT_REQUEST = 2
NAT_RESPONSE = 3
NAT_REQUEST_MODELDEF = 4
NAT_MODELDEF = 5
NAT_REQUEST_FRAMEOFDATA = 6
NAT_FRAMEOFDATA = 7
NAT_MESSAGESTRING = 8
NAT_DISCONNECT = 9
NAT_KEEPALIVE = 10
NAT_UNRECOGNIZED_REQUEST = 100

DEFAULT_COMMAND_PORT = 1510
DEFAULT_DATA_PORT = 1511
DEFAULT_MULTICAST_GROUP = "239.255.42.99"

RIGID_BODY_BYTES = 38  # id, position, quaternion, error, params (3.0+)
LABELED_MARKER_BYTES = 26  # id, position, size, params, residual (3.0+)
SERVER_NAME_BYTES = 256

T = TypeVar("T")


@dataclass(frozen=True, order=True)
class NatNetVersion:
    """A NatNet bitstream version; ordering compares major, minor, build, revision."""

    major: int
    minor: int
    build: int = 0
    revision: int = 0

    def __post_init__(self) -> None:
        for part in (self.major, self.minor, self.build, self.revision):
            if not 0 <= part <= 255:
                raise NatNetProtocolError(f"NatNet version parts are bytes, got {self}")

    def __str__(self) -> str:
        return f"{self.major}.{self.minor}.{self.build}.{self.revision}"

    def check_supported(self) -> None:
        """Raise unless this parser knows the layout (3.0, 3.1, 4.0, 4.1; 4.x read as 4.1)."""
        if self.major not in (3, 4):
            raise NatNetProtocolError(f"unsupported NatNet version {self}; supported: 3.0, 3.1, 4.0, 4.1")

    @property
    def has_section_sizes(self) -> bool:
        """4.1 added a byte count after every frame section count and model definition."""
        return (self.major, self.minor) >= (4, 1)

    @property
    def has_assets(self) -> bool:
        """Trained markerset assets are streamed from 4.1 (Motive 3.1)."""
        return (self.major, self.minor) >= (4, 1)

    @property
    def has_precision_timestamp(self) -> bool:
        """The PTP precision timestamp is in the frame suffix from 4.1."""
        return (self.major, self.minor) >= (4, 1)

    @property
    def has_marker_names(self) -> bool:
        """Rigid body descriptions carry their markers' names from 4.0."""
        return self.major >= 4


@dataclass(frozen=True)
class RigidBody:
    """One rigid body sample in Motive's frame (y up). Quaternion layout: x, y, z, w."""

    id: int
    position_m: Vec3
    orientation_xyzw: tuple[float, float, float, float]
    mean_error_m: float
    params: int

    @property
    def tracking_valid(self) -> bool:
        return bool(self.params & 0x01)

    def __post_init__(self) -> None:
        if len(self.position_m) != 3 or len(self.orientation_xyzw) != 4:
            raise NatNetProtocolError(f"rigid body {self.id}: position needs 3, orientation_xyzw 4 values")


@dataclass(frozen=True)
class LabeledMarker:
    """A labeled marker (also the marker layout inside assets)."""

    id: int
    position_m: Vec3
    size_m: float
    params: int
    residual_m: float


@dataclass(frozen=True)
class MarkerSet:
    name: str
    positions_m: tuple[Vec3, ...]


@dataclass(frozen=True)
class Skeleton:
    id: int
    rigid_bodies: tuple[RigidBody, ...]


@dataclass(frozen=True)
class Asset:
    """A trained markerset asset (NatNet 4.1+)."""

    id: int
    rigid_bodies: tuple[RigidBody, ...]
    markers: tuple[LabeledMarker, ...]


@dataclass(frozen=True)
class AnalogDevice:
    """A force plate or peripheral device: per channel, the samples in this frame."""

    id: int
    channels: tuple[tuple[float, ...], ...]


@dataclass(frozen=True)
class FrameTiming:
    """Frame suffix. Tick stamps are in the host's high-resolution clock (ServerInfo)."""

    timecode: int
    timecode_subframe: int
    timestamp_s: float
    camera_mid_exposure_ticks: int
    data_received_ticks: int
    transmit_ticks: int
    precision_timestamp_s: int  # 0 unless 4.1+ and a precision clock (PTP) is set up
    precision_timestamp_fraction: int
    params: int

    @property
    def is_recording(self) -> bool:
        return bool(self.params & 0x01)

    @property
    def tracked_models_changed(self) -> bool:
        return bool(self.params & 0x02)

    def __post_init__(self) -> None:
        if not math.isfinite(self.timestamp_s):
            raise NatNetProtocolError(f"frame timestamp is not finite: {self.timestamp_s!r}")


@dataclass(frozen=True)
class FrameOfData:
    """One decoded NAT_FRAMEOFDATA message (Motive frame, metres)."""

    frame_number: int
    marker_sets: tuple[MarkerSet, ...]
    unlabeled_markers_m: tuple[Vec3, ...]
    rigid_bodies: tuple[RigidBody, ...]
    skeletons: tuple[Skeleton, ...]
    assets: tuple[Asset, ...]
    labeled_markers: tuple[LabeledMarker, ...]
    force_plates: tuple[AnalogDevice, ...]
    devices: tuple[AnalogDevice, ...]
    timing: FrameTiming

    def rigid_body(self, body_id: int) -> RigidBody | None:
        """The top-level rigid body with ``body_id``, or None if not in this frame."""
        return next((body for body in self.rigid_bodies if body.id == body_id), None)


@dataclass(frozen=True)
class ServerInfo:
    """The NAT_SERVERINFO answer to NAT_CONNECT; its NatNet version selects the parser."""

    app_name: str
    app_version: tuple[int, int, int, int]
    natnet_version: NatNetVersion
    high_res_clock_hz: int | None = None
    data_port: int | None = None
    is_multicast: bool | None = None
    multicast_group: str | None = None


def parse_header(packet: bytes | bytearray | memoryview) -> tuple[int, bytes]:
    """(message id, payload) of one datagram; the payload is cut to the declared length."""
    reader = ByteReader(packet, "NatNet packet")
    message_id, size = reader.unpack("HH", "header")
    if size > reader.remaining:
        raise reader.fail(f"payload declares {size} bytes but {reader.remaining} arrived")
    return int(message_id), bytes(packet[4 : 4 + size])


def parse_server_info(payload: bytes) -> ServerInfo:
    """Decode a NAT_SERVERINFO payload (the fields after 264 bytes are optional, 3.0+)."""
    reader = ByteReader(payload, "NAT_SERVERINFO")
    raw_name = reader.unpack(f"{SERVER_NAME_BYTES}s", "application name")[0]
    name = raw_name.split(b"\0", 1)[0].decode("utf-8", errors="replace")
    major, minor, build, revision = (int(v) for v in reader.unpack("4B", "application version"))
    app_version = (major, minor, build, revision)
    natnet_version = NatNetVersion(*reader.unpack("4B", "NatNet version"))
    if reader.remaining == 0:
        return ServerInfo(name, app_version, natnet_version)
    clock_hz, data_port, multicast = reader.unpack("QHB", "server description")
    group = ".".join(str(b) for b in reader.unpack("4B", "multicast group"))
    return ServerInfo(name, app_version, natnet_version, clock_hz, data_port, bool(multicast), group)


def _section(
    reader: ByteReader, version: NatNetVersion, field: str, min_item_bytes: int, parse_item: Callable[[ByteReader], T]
) -> tuple[T, ...]:
    """A counted section; in 4.1+ its declared byte count must match what was read."""
    count = reader.count(f"{field} count", min_item_bytes)
    declared = int(reader.one("i", f"{field} byte count")) if version.has_section_sizes else None
    start = reader.offset
    items = reader.repeat(count, parse_item)
    if declared is not None and reader.offset - start != declared:
        raise reader.fail(f"{field} declares {declared} bytes but holds {reader.offset - start}")
    return items


def _rigid_body(reader: ByteReader) -> RigidBody:
    body_id, x, y, z, qx, qy, qz, qw, error, params = reader.unpack("i7ffh", "rigid body")
    return RigidBody(body_id, (x, y, z), (qx, qy, qz, qw), error, params)


def _labeled_marker(reader: ByteReader) -> LabeledMarker:
    marker_id, x, y, z, size, params, residual = reader.unpack("i4fhf", "labeled marker")
    return LabeledMarker(marker_id, (x, y, z), size, params, residual)


def _positions(reader: ByteReader, field: str) -> tuple[Vec3, ...]:
    count = reader.count(field, 12)
    return reader.repeat(count, lambda r: r.vec3(field))


def _marker_set(reader: ByteReader) -> MarkerSet:
    return MarkerSet(reader.cstring("marker set name"), _positions(reader, "marker set markers"))


def _skeleton(reader: ByteReader) -> Skeleton:
    skeleton_id = int(reader.one("i", "skeleton id"))
    count = reader.count("skeleton rigid body count", RIGID_BODY_BYTES)
    return Skeleton(skeleton_id, reader.repeat(count, _rigid_body))


def _asset(reader: ByteReader) -> Asset:
    asset_id = int(reader.one("i", "asset id"))
    bodies = reader.repeat(reader.count("asset rigid body count", RIGID_BODY_BYTES), _rigid_body)
    markers = reader.repeat(reader.count("asset marker count", LABELED_MARKER_BYTES), _labeled_marker)
    return Asset(asset_id, bodies, markers)


def _analog_device(reader: ByteReader) -> AnalogDevice:
    device_id = int(reader.one("i", "device id"))
    channel_count = reader.count("device channel count", 4)

    def channel(r: ByteReader) -> tuple[float, ...]:
        n = r.count("device channel frame count", 4)
        return tuple(float(v) for v in r.unpack(f"{n}f", "device channel samples"))

    return AnalogDevice(device_id, reader.repeat(channel_count, channel))


def _timing(reader: ByteReader, version: NatNetVersion) -> FrameTiming:
    timecode, subframe, timestamp_s, mid, received, transmit = reader.unpack("IIdQQQ", "frame timing")
    precision = reader.unpack("II", "precision timestamp") if version.has_precision_timestamp else (0, 0)
    params, end_tag = reader.unpack("hi", "frame params and end-of-data tag")
    if end_tag != 0:
        raise reader.fail(f"end-of-data tag is {end_tag}, expected 0")
    return FrameTiming(timecode, subframe, timestamp_s, mid, received, transmit, *precision, params)


def parse_frame_of_data(payload: bytes, version: NatNetVersion) -> FrameOfData:
    """Decode a NAT_FRAMEOFDATA payload streamed with bitstream ``version``."""
    version.check_supported()
    reader = ByteReader(payload, f"NAT_FRAMEOFDATA (NatNet {version})")
    frame_number = int(reader.one("i", "frame number"))
    marker_sets = _section(reader, version, "marker sets", 5, _marker_set)
    unlabeled = _section(reader, version, "unlabeled markers", 12, lambda r: r.vec3("unlabeled marker"))
    bodies = _section(reader, version, "rigid bodies", RIGID_BODY_BYTES, _rigid_body)
    skeletons = _section(reader, version, "skeletons", 8, _skeleton)
    assets = _section(reader, version, "assets", 12, _asset) if version.has_assets else ()
    labeled = _section(reader, version, "labeled markers", LABELED_MARKER_BYTES, _labeled_marker)
    plates = _section(reader, version, "force plates", 8, _analog_device)
    devices = _section(reader, version, "devices", 8, _analog_device)
    timing = _timing(reader, version)
    reader.expect_end()
    return FrameOfData(
        frame_number, marker_sets, unlabeled, bodies, skeletons, assets, labeled, plates, devices, timing
    )
