"""NAT_MODELDEF: the data descriptions that give streamed ids their names.

Frames carry only rigid body ids; the model definitions map names set in Motive
(e.g. ``receiver_left_hand``) to those ids. Payload: int32 dataset count, then
per dataset int32 type ([4.1+] followed by an int32 byte count of the dataset):

- 0 marker set: cstring name, int32 n, n cstring marker names
- 1 rigid body: cstring name, int32 id, int32 parent id, 3 float32 offset,
  int32 n markers, n x 3 float32 marker offsets, n int32 active labels,
  [4.0+] n cstring marker names
- 2 skeleton: cstring name, int32 id, int32 n, n rigid body descriptions
- 3 force plate, 4 device, 5 camera: read through and not kept
- 6 asset and unknown types: skipped by their byte count (4.1+), else an error
"""

from __future__ import annotations

from dataclasses import dataclass

from shared.mocap.errors import NatNetProtocolError
from shared.mocap.natnet import NatNetVersion
from shared.mocap.natnet_bytes import ByteReader, Vec3

DATASET_MARKER_SET = 0
DATASET_RIGID_BODY = 1
DATASET_SKELETON = 2
DATASET_FORCE_PLATE = 3
DATASET_DEVICE = 4
DATASET_CAMERA = 5


@dataclass(frozen=True)
class MarkerSetDescription:
    name: str
    marker_names: tuple[str, ...]


@dataclass(frozen=True)
class RigidBodyDescription:
    """A rigid body as defined in Motive; ``id`` is the one frames carry."""

    name: str
    id: int
    parent_id: int
    offset_m: Vec3
    marker_offsets_m: tuple[Vec3, ...] = ()
    marker_active_labels: tuple[int, ...] = ()
    marker_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if len(self.marker_active_labels) != len(self.marker_offsets_m):
            raise NatNetProtocolError(f"rigid body {self.name!r}: one active label per marker offset")
        if self.marker_names and len(self.marker_names) != len(self.marker_offsets_m):
            raise NatNetProtocolError(f"rigid body {self.name!r}: one name per marker, or none")


@dataclass(frozen=True)
class SkeletonDescription:
    name: str
    id: int
    bones: tuple[RigidBodyDescription, ...]


@dataclass(frozen=True)
class ModelDefinitions:
    """The descriptions this client uses; other dataset types are counted only."""

    marker_sets: tuple[MarkerSetDescription, ...] = ()
    rigid_bodies: tuple[RigidBodyDescription, ...] = ()
    skeletons: tuple[SkeletonDescription, ...] = ()
    skipped_count: int = 0

    def rigid_body_ids(self) -> dict[str, int]:
        """Top-level rigid body name -> streamed id."""
        return {body.name: body.id for body in self.rigid_bodies}


def _rigid_body_description(reader: ByteReader, version: NatNetVersion) -> RigidBodyDescription:
    name = reader.cstring("rigid body name")
    body_id, parent_id, x, y, z = reader.unpack("ii3f", "rigid body description")
    count = reader.count("rigid body marker count", 16)
    offsets = reader.repeat(count, lambda r: r.vec3("rigid body marker offset"))
    labels = tuple(int(v) for v in reader.unpack(f"{count}i", "rigid body marker active labels"))
    names = reader.repeat(count, lambda r: r.cstring("rigid body marker name")) if version.has_marker_names else ()
    return RigidBodyDescription(name, body_id, parent_id, (x, y, z), offsets, labels, names)


def _marker_set_description(reader: ByteReader) -> MarkerSetDescription:
    name = reader.cstring("marker set name")
    count = reader.count("marker set marker count", 1)
    return MarkerSetDescription(name, reader.repeat(count, lambda r: r.cstring("marker name")))


def _skeleton_description(reader: ByteReader, version: NatNetVersion) -> SkeletonDescription:
    name = reader.cstring("skeleton name")
    skeleton_id = int(reader.one("i", "skeleton id"))
    count = reader.count("skeleton bone count", 25)
    return SkeletonDescription(name, skeleton_id, reader.repeat(count, lambda r: _rigid_body_description(r, version)))


def _channel_names(reader: ByteReader, field: str) -> None:
    count = reader.count(f"{field} channel count", 1)
    reader.repeat(count, lambda r: r.cstring(f"{field} channel name"))


def _read_through(reader: ByteReader, dataset_type: int) -> None:
    """Consume a force plate, device or camera description (kept for 3.x / 4.0, which have no sizes)."""
    if dataset_type == DATASET_FORCE_PLATE:
        reader.one("i", "force plate id")
        reader.cstring("force plate serial")
        reader.unpack("2f3f144f12fii", "force plate geometry and calibration")
        _channel_names(reader, "force plate")
    elif dataset_type == DATASET_DEVICE:
        reader.one("i", "device id")
        reader.cstring("device name")
        reader.cstring("device serial")
        reader.unpack("ii", "device type")
        _channel_names(reader, "device")
    elif dataset_type == DATASET_CAMERA:
        reader.cstring("camera name")
        reader.unpack("7f", "camera pose")
    else:
        raise reader.fail(f"unknown dataset type {dataset_type} (known 0-5) and no byte count to skip it")


def parse_model_def(payload: bytes, version: NatNetVersion) -> ModelDefinitions:
    """Decode a NAT_MODELDEF payload streamed with bitstream ``version``."""
    version.check_supported()
    reader = ByteReader(payload, f"NAT_MODELDEF (NatNet {version})")
    count = reader.count("dataset count", 4)
    marker_sets: list[MarkerSetDescription] = []
    bodies: list[RigidBodyDescription] = []
    skeletons: list[SkeletonDescription] = []
    skipped = 0
    for _ in range(count):
        dataset_type = int(reader.one("i", "dataset type"))
        declared = reader.count("dataset byte count", 1) if version.has_section_sizes else None
        start = reader.offset
        if dataset_type == DATASET_MARKER_SET:
            marker_sets.append(_marker_set_description(reader))
        elif dataset_type == DATASET_RIGID_BODY:
            bodies.append(_rigid_body_description(reader, version))
        elif dataset_type == DATASET_SKELETON:
            skeletons.append(_skeleton_description(reader, version))
        elif declared is not None:
            reader.unpack(f"{declared}x", "skipped dataset")
            skipped += 1
        else:
            _read_through(reader, dataset_type)
            skipped += 1
        if declared is not None and reader.offset - start != declared:
            held = reader.offset - start
            raise reader.fail(f"dataset type {dataset_type} declares {declared} bytes but holds {held}")
    reader.expect_end()
    return ModelDefinitions(tuple(marker_sets), tuple(bodies), tuple(skeletons), skipped)
