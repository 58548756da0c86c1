"""The 355-column layout of the bimanual handover dataset (OptiTrack Motive export).

One place names every column so the loader selects by header name (never by position)
and the generator writes exactly the same header as the published files.
"""

from __future__ import annotations

from typing import Final, Literal

Side = Literal["left", "right"]

INDEX_COLUMN: Final = "Index"
GIVER_PHASE_COLUMN: Final = "Giver"
RECEIVER_PHASE_COLUMN: Final = "Receiver"
TIME_COLUMN: Final = "Time"

BONES: Final[tuple[str, ...]] = (
    "Hip", "Ab", "Chest", "Neck", "Head",
    "LShoulder", "LUArm", "LFArm", "LHand",
    "RShoulder", "RUArm", "RFArm", "RHand",
)
"""Motive's 13 upper-body skeleton bones, in export order."""

MARKERS: Final[tuple[str, ...]] = (
    "HeadTop", "HeadFront", "HeadSide", "BackTop", "BackLeft", "BackRight", "Chest",
    "WaistLFront", "WaistRFront", "WaistLBack", "WaistRBack",
    "LShoulderTop", "LShoulderBack", "LUArmHigh", "LElbowOut", "LFArmHigh",
    "LWristOut", "LWristIn", "LHandOut",
    "RShoulderTop", "RShoulderBack", "RUArmHigh", "RElbowOut", "RFArmHigh",
    "RWristOut", "RWristIn", "RHandOut",
)
"""27 skeleton markers (one consistent set; the loader never needs them)."""

AXES_XYZ: Final = ("X", "Y", "Z")
AXES_XYZW: Final = ("X", "Y", "Z", "W")
OBJECT_BODY: Final = "object"

PHASE_NAMES: Final[tuple[str, ...]] = ("reach", "transfer", "retreat")
"""Phase label text in the dataset; the index is the integer phase used everywhere."""


def bone_position(participant: str, bone: str) -> tuple[str, str, str]:
    """Header names of one bone's position (metres, Motive frame)."""
    return tuple(f"Bone:{participant}:{bone}:Position:{a}" for a in AXES_XYZ)  # type: ignore[return-value]


def bone_orientation(participant: str, bone: str) -> tuple[str, ...]:
    """Header names of one bone's orientation quaternion, layout xyzw."""
    return tuple(f"Bone:{participant}:{bone}:Orientation:{a}" for a in AXES_XYZW)


def marker_position(participant: str, marker: str) -> tuple[str, str, str]:
    """Header names of one skeleton marker's position."""
    return tuple(f"Bone Marker:{participant}:{marker}:Position:{a}" for a in AXES_XYZ)  # type: ignore[return-value]


def object_position() -> tuple[str, str, str]:
    """Header names of the handed-over object's position."""
    return tuple(f"Rigid Body:{OBJECT_BODY}:Position:{a}" for a in AXES_XYZ)  # type: ignore[return-value]


def object_orientation() -> tuple[str, ...]:
    """Header names of the object's orientation quaternion, layout xyzw."""
    return tuple(f"Rigid Body:{OBJECT_BODY}:Orientation:{a}" for a in AXES_XYZW)


def hand_position(participant: str, side: Side) -> tuple[str, str, str]:
    """Header names of a participant's hand bone position (LHand / RHand)."""
    return bone_position(participant, "LHand" if side == "left" else "RHand")


def participant_columns(participant: str) -> list[str]:
    """The 172 columns of one participant: 13 bones x 7, then 27 markers x 3."""
    cols: list[str] = []
    for bone in BONES:
        cols += bone_position(participant, bone)
        cols += bone_orientation(participant, bone)
    for marker in MARKERS:
        cols += marker_position(participant, marker)
    return cols


def all_columns(giver: str, receiver: str) -> list[str]:
    """The full 355-column header of one take, giver first, in export order."""
    cols = [INDEX_COLUMN, GIVER_PHASE_COLUMN, RECEIVER_PHASE_COLUMN, TIME_COLUMN]
    cols += participant_columns(giver)
    cols += participant_columns(receiver)
    cols += list(object_position()) + list(object_orientation())
    return cols


N_COLUMNS: Final = 4 + 2 * (len(BONES) * 7 + len(MARKERS) * 3) + 7
assert N_COLUMNS == 355
