"""The cell as a live 3-D web page, drawn with viser.

viser serves a three.js page from the Python process (the page ships inside the
wheel: nothing is fetched at run time) and keeps every connected browser in step
over a WebSocket; its ``ViserUrdf`` draws a URDF's meshes through yourdfpy. So the
arms here come from the same generated bimanual URDF the IK and the simulator
load (shared/robot), posed at the *measured* joints of ``robot/state``.

Everything is a plain method taking contract values, so the viewer service only
routes messages here, and the drawing is testable without a bus.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from shared.mocap.figure import Segment, Stance, figure_segments, segment_rgba
from shared.overview_camera import OVERVIEW_CAMERA_POS_M
from shared.receiver_palm import RECEIVER_PALM_HALF_M
from shared.robot import MountConfig, arm_joint_names, bimanual_urdf, finger_joint_names

ARM_RGB = (0.16, 0.62, 0.52)  # teal: nothing else in the cell has this colour
OBJECT_RGB = (0.85, 0.45, 0.15)
PLANNED_RGB = (0.85, 0.20, 0.75)
CONSTRAINED_RGB = (0.95, 0.80, 0.10)
GRIP_RGB = (0.90, 0.15, 0.15)
CAMERA_FOV_RAD = np.radians(45.0)  # vertical, as three.js has it
VIEW_TARGET_M = (0.8, 0.0, 0.9)  # right of the cell centre: the scene sits left of the side panel
SIDES = ("left", "right")


def _rgb255(rgb: Sequence[float]) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in rgb[:3])  # type: ignore[return-value]


def quat_z_to(direction: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) turning +z onto ``direction``."""
    d = direction / np.linalg.norm(direction)
    w = 1.0 + d[2]
    if w < 1e-9:  # pointing straight down: half a turn about x
        return np.array([0.0, 1.0, 0.0, 0.0])
    q = np.array([w, -d[1], d[0], 0.0])
    return q / np.linalg.norm(q)


@dataclass(frozen=True)
class ObjectShape:
    """What ``event/handover_start`` says about the object: shape and size (x, y, z) [m]."""

    shape: str
    size_m: tuple[float, float, float]

    @classmethod
    def from_detail(cls, detail: dict) -> ObjectShape | None:
        """From a ``handover_start`` detail; None when the sizes are missing or not
        positive numbers below 5 m (the viewer then keeps what it shows)."""
        try:
            size_m = tuple(float(detail[k]) for k in ("depth_m", "width_m", "height_m"))
        except (KeyError, TypeError, ValueError):
            return None
        if not all(0.0 < s < 5.0 for s in size_m):
            return None
        return cls(str(detail.get("shape", "box")), size_m)  # type: ignore[arg-type]


UNKNOWN_OBJECT = ObjectShape("box", (0.12, 0.2, 0.04))


class CellView:
    """Scene nodes of one cell on a viser server; each ``show_*`` moves what it names."""

    def __init__(self, server, mount: MountConfig = MountConfig()) -> None:
        import yourdfpy
        from viser.extras import ViserUrdf

        self.server = server
        scene = server.scene
        scene.set_up_direction("+z")
        # where the sim video's overview camera stands: both arms and the whole person in view
        camera = server.initial_camera
        camera.position, camera.look_at = OVERVIEW_CAMERA_POS_M, VIEW_TARGET_M
        camera.up, camera.fov = (0.0, 0.0, 1.0), float(CAMERA_FOV_RAD)
        scene.add_grid("/floor", width=4.0, height=4.0, position=(0.5, 0.0, 0.0), cell_size=0.25)
        urdf = yourdfpy.URDF.load(str(bimanual_urdf(mount)), build_scene_graph=True, load_meshes=True)
        self.robot = ViserUrdf(server, urdf, root_node_name="/robot", mesh_color_override=ARM_RGB)
        names = self.robot.get_actuated_joint_names()
        self._arm_slots = np.array([names.index(n) for n in arm_joint_names(mount)])
        self._finger_slots = np.array([names.index(n) for n in finger_joint_names(mount)])
        self._cfg = np.zeros(len(names))
        self._object_shape: ObjectShape | None = None
        self._object = None
        self.show_object_shape(UNKNOWN_OBJECT)  # until a handover_start names it (a viewer may join late)
        self._palms = {s: scene.add_box(f"/receiver/{s}_palm", color=_rgb255(segment_rgba("forearm")),
                                        dimensions=tuple(2 * h for h in RECEIVER_PALM_HALF_M), visible=False)
                       for s in SIDES}
        self._figure: dict[str, object] = {}
        self._planned = {s: scene.add_icosphere(f"/plan/planned_{s}", radius=0.025, color=_rgb255(PLANNED_RGB),
                                                visible=False) for s in SIDES}
        self._constrained = {s: scene.add_icosphere(f"/plan/constrained_{s}", radius=0.02,
                                                    color=_rgb255(CONSTRAINED_RGB), visible=False) for s in SIDES}
        self._grip = None

    def show_robot(self, q: Sequence[float], gripper: Sequence[float]) -> None:
        """Both arms at measured joints ``q`` (14) and gripper openings (2) [m]."""
        self._cfg[self._arm_slots] = q
        self._cfg[self._finger_slots] = np.asarray(gripper) / 2.0  # each finger travels half the opening
        self.robot.update_cfg(self._cfg)

    def show_object_shape(self, shape: ObjectShape) -> None:
        if shape == self._object_shape:
            return
        if self._object is not None:
            self._object.remove()
        depth_m, width_m, height_m = shape.size_m
        scene, color = self.server.scene, _rgb255(OBJECT_RGB)
        if shape.shape == "cylinder":
            self._object = scene.add_cylinder("/object", radius=depth_m / 2, height=height_m, color=color)
        elif shape.shape == "sphere":
            self._object = scene.add_icosphere("/object", radius=depth_m / 2, color=color)
        else:
            self._object = scene.add_box("/object", color=color, dimensions=(depth_m, width_m, height_m))
        self._object_shape = shape

    def show_object_pose(self, position: Sequence[float], quat_wxyz: Sequence[float]) -> None:
        if self._object is not None:
            self._object.position, self._object.wxyz = tuple(position), tuple(quat_wxyz)

    def show_receiver(self, left: Sequence[float], right: Sequence[float], stance: Stance) -> None:
        """The tracked palms and the person drawn around them."""
        for side, hand in zip(SIDES, (left, right)):
            self._palms[side].position, self._palms[side].visible = tuple(hand), True
        for segment in figure_segments(stance, left, right):
            self._show_segment(segment)

    def _show_segment(self, segment: Segment) -> None:
        node = self._figure.get(segment.name)
        color = _rgb255(segment_rgba(segment.name))
        length_m = float(np.linalg.norm(segment.end - segment.start))
        if segment.name == "head" or length_m < 1e-6:
            if node is None:
                node = self._figure[segment.name] = self.server.scene.add_icosphere(
                    f"/receiver/{segment.name}", radius=segment.radius_m, color=color)
            node.radius, node.position = segment.radius_m, tuple(segment.start)
            return
        if node is None:
            node = self._figure[segment.name] = self.server.scene.add_cylinder(
                f"/receiver/{segment.name}", radius=segment.radius_m, height=length_m, color=color)
        node.radius, node.height = segment.radius_m, length_m
        node.position = tuple((segment.start + segment.end) / 2)
        node.wxyz = tuple(quat_z_to(segment.end - segment.start))

    def show_plan(self, left: Sequence[float], right: Sequence[float]) -> None:
        """The planner's predicted hands."""
        for side, hand in zip(SIDES, (left, right)):
            self._planned[side].position, self._planned[side].visible = tuple(hand), True

    def show_grip(self, left: Sequence[float], right: Sequence[float]) -> None:
        """The grip stage's constrained hands, and the grip vector between them."""
        for side, hand in zip(SIDES, (left, right)):
            self._constrained[side].position, self._constrained[side].visible = tuple(hand), True
        points = np.array([[right, left]], dtype=np.float32)
        if self._grip is None:
            self._grip = self.server.scene.add_line_segments("/plan/grip", points, _rgb255(GRIP_RGB),
                                                             thickness=0.008)
        else:
            self._grip.points = points
