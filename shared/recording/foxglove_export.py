"""``handover export --foxglove``: a recording as a file Foxglove displays.

Every contract key becomes a JSON channel with its JSON Schema (generated from the
contract), so the raw messages are readable in any panel; the 3-D panel gets
Foxglove's own ``FrameTransforms`` and ``SceneUpdate`` (``foxglove-sdk``): each link
of both arms by forward kinematics of the project's robot model at every measured
``robot/state``, the object's pose and box, the receiver's hands, the grip stage's
hand targets. Lenient like the recorder: an invalid payload is counted and left out.
"""

from __future__ import annotations

import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shared.contract import (
    GripPlan,
    HandoverStart,
    Message,
    ReceiverHands,
    RobotState,
    decode_for_key,
    message_type_for_key,
)
from shared.contract.json_schema import message_schema
from shared.errors import ContractError
from shared.recording.reading import load_recording

WORLD_FRAME = "world"
OBJECT_FRAME = "object"
DEFAULT_OBJECT_SIZE_M = (0.1, 0.1, 0.1)
ARM_LINKS = ("link0", "link1", "link2", "link3", "link4", "link5", "link6", "link7", "hand", "tcp")
"""Per arm (after the ``left_``/``right_`` prefix): the frames drawn and published, base to TCP."""


@dataclass
class ExportSummary:
    """What was written: messages per output topic, what was left out and why."""

    path: str
    messages: Counter = field(default_factory=Counter)
    skipped_invalid: Counter = field(default_factory=Counter)
    truncated: str | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"path": self.path, "messages": dict(self.messages), "skipped_invalid": dict(self.skipped_invalid),
                "truncated": self.truncated}


def view_topic(cell: str, name: str) -> str:
    """Topics of the 3-D view: ``handover/<cell>/view/{transforms,scene}``."""
    return f"handover/{cell}/view/{name}"


class _Kinematics:
    """World pose of every drawn link at a measured q, through the project's robot model."""

    def __init__(self, tree: dict[str, Any]) -> None:
        from shared.config import section
        from shared.kinematics.placo_model import PlacoBimanual
        from shared.robot import MountConfig

        self.model = PlacoBimanual(section(tree, "robot", MountConfig), with_collisions=False)
        self.frames = [f"{side}_{link}" for side in ("left", "right") for link in ARM_LINKS]

    def poses(self, q: tuple[float, ...]) -> dict[str, np.ndarray]:
        self.model.set_q(np.clip(np.asarray(q), self.model.limits.lower, self.model.limits.upper))
        return {frame: np.array(self.model.robot.get_T_world_frame(frame)) for frame in self.frames}


def _quat_xyzw(rotation: np.ndarray):
    from scipy.spatial.transform import Rotation

    from foxglove.messages import Quaternion

    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return Quaternion(x=float(x), y=float(y), z=float(z), w=float(w))


def _vector(values) -> Any:
    from foxglove.messages import Vector3

    return Vector3(x=float(values[0]), y=float(values[1]), z=float(values[2]))


class _View:
    """Builds the 3-D view's messages from contract messages."""

    def __init__(self, kinematics: _Kinematics) -> None:
        self.kinematics = kinematics
        self.object_size_m = DEFAULT_OBJECT_SIZE_M

    def transforms(self, state: RobotState, stamp):
        from foxglove.messages import FrameTransform, FrameTransforms, Quaternion

        def transform(child: str, translation, rotation) -> FrameTransform:
            return FrameTransform(timestamp=stamp, parent_frame_id=WORLD_FRAME, child_frame_id=child,
                                  translation=_vector(translation), rotation=rotation)

        poses = self.kinematics.poses(state.q)
        items = [transform(frame, pose[:3, 3], _quat_xyzw(pose[:3, :3])) for frame, pose in poses.items()]
        w, x, y, z = state.object.quat_wxyz
        items.append(transform(OBJECT_FRAME, state.object.position, Quaternion(x=x, y=y, z=z, w=w)))
        return FrameTransforms(transforms=items), poses

    def robot_scene(self, poses: dict[str, np.ndarray], stamp):
        from foxglove.messages import Color, CubePrimitive, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate

        arm_color = Color(r=0.85, g=0.85, b=0.9, a=1.0)
        lines = []
        for side in ("left", "right"):
            points = [Point3(x=float(p[0, 3]), y=float(p[1, 3]), z=float(p[2, 3]))
                      for frame, p in poses.items() if frame.startswith(side)]
            lines.append(LinePrimitive(thickness=0.04, points=points, color=arm_color))
        robot = SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="robot", lines=lines,
                            spheres=[self._sphere(poses[f"{side}_tcp"][:3, 3], 0.03, (0.2, 0.4, 1.0)) for side in ("left", "right")])
        identity = Pose(position=_vector((0, 0, 0)), orientation=Quaternion(x=0, y=0, z=0, w=1))
        box = SceneEntity(timestamp=stamp, frame_id=OBJECT_FRAME, id="object", frame_locked=True, cubes=[
            CubePrimitive(pose=identity, size=_vector(self.object_size_m), color=Color(r=0.9, g=0.6, b=0.2, a=0.8))])
        return SceneUpdate(entities=[robot, box])

    def receiver_scene(self, frame: ReceiverHands, stamp):
        from foxglove.messages import SceneEntity, SceneUpdate

        spheres = [self._sphere(hand, 0.045, (0.2, 0.8, 0.3)) for hand in (frame.left, frame.right)]
        return SceneUpdate(entities=[SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="receiver", spheres=spheres)])

    def targets_scene(self, plan: GripPlan, stamp):
        from foxglove.messages import SceneEntity, SceneUpdate

        spheres = [self._sphere(hand, 0.02, (1.0, 0.2, 0.2)) for hand in (plan.left, plan.right)]
        return SceneUpdate(entities=[SceneEntity(timestamp=stamp, frame_id=WORLD_FRAME, id="grip_targets", spheres=spheres)])

    def on_start(self, start: HandoverStart) -> None:
        """The announced object's box, shown at the object's pose from then on."""
        self.object_size_m = (start.detail.depth_m, start.detail.width_m, start.detail.height_m)

    @staticmethod
    def _sphere(position, diameter_m: float, rgb: tuple[float, float, float]):
        from foxglove.messages import Color, Pose, Quaternion, SpherePrimitive

        return SpherePrimitive(pose=Pose(position=_vector(position), orientation=Quaternion(x=0, y=0, z=0, w=1)),
                               size=_vector((diameter_m,) * 3), color=Color(r=rgb[0], g=rgb[1], b=rgb[2], a=1.0))


def export_foxglove(source: Path, out: Path) -> ExportSummary:
    """Write ``out`` from the recording ``source`` (see the module doc)."""
    import foxglove
    from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel
    from foxglove.messages import Timestamp

    from shared.config import load_config
    from shared.recording.provenance import RECORDING_METADATA

    recording = load_recording(source)
    summary = ExportSummary(str(out), truncated=recording.truncated)
    recorded = recording.metadata.get(RECORDING_METADATA, {}).get("json")
    tree = json.loads(recorded)["tree"] if recorded else load_config()
    view = _View(_Kinematics(tree))
    context = foxglove.Context()
    out.parent.mkdir(parents=True, exist_ok=True)
    channels: dict[str, Any] = {}

    def channel(topic: str, make):
        if topic not in channels:
            channels[topic] = make(topic)
        return channels[topic]

    with foxglove.open_mcap(out, allow_overwrite=True, context=context) as writer:
        for name, metadata in recording.metadata.items():
            writer.write_metadata(name, metadata)
        for sample in recording.samples:
            try:
                message = decode_for_key(sample.key, sample.data)
            except ContractError:
                summary.skipped_invalid[sample.key] += 1
                continue
            message_type = message_type_for_key(sample.key)
            json_channel = channel(sample.key, lambda topic: foxglove.Channel(
                topic, schema=message_schema(message_type), context=context))
            json_channel.log(message.to_wire(), log_time=sample.log_time_ns)
            summary.messages[sample.key] += 1
            cell = sample.key.split("/")[1]
            stamp = Timestamp.from_epoch_secs(sample.log_time_ns / 1e9)
            for topic, kind, view_message in _view_messages(view, message, cell, stamp):
                channel(topic, lambda t: (FrameTransformsChannel if kind == "tf" else SceneUpdateChannel)(
                    t, context=context)).log(view_message, log_time=sample.log_time_ns)
                summary.messages[topic] += 1
    return summary


def _view_messages(view: _View, message: Message, cell: str, stamp) -> list[tuple[str, str, Any]]:
    """(topic, kind, message) of the 3-D view for one contract message."""
    scene = view_topic(cell, "scene")
    match message:
        case RobotState() as state:
            transforms, poses = view.transforms(state, stamp)
            return [(view_topic(cell, "transforms"), "tf", transforms), (scene, "scene", view.robot_scene(poses, stamp))]
        case ReceiverHands() as frame:
            return [(scene, "scene", view.receiver_scene(frame, stamp))]
        case GripPlan() as plan:
            return [(scene, "scene", view.targets_scene(plan, stamp))]
        case HandoverStart() as start:
            view.on_start(start)
    return []
