"""Generate one URDF holding both Panda arms under a common ``torso`` root.

Why generate instead of shipping a file: mesh paths must point at the installed
``example-robot-data`` wheel (absolute, so PlaCo/pinocchio and MuJoCo both find them
without ROS package resolution), and the mount is configuration. Output is cached
under ``models/robot/generated/`` keyed by a hash of everything that shapes it, and
written atomically so concurrent services can race on first use safely.

Geometry choices:
- visuals are the wheel's collision **STL** meshes (MuJoCo cannot read .dae);
- collisions are spheres/cylinders (``collision="primitive"``, default: fast, exact
  distances for the IK's self-collision constraint) or the STL meshes (``"mesh"``);
- ``<prefix>tcp`` is the wheel's hand TCP (between the fingertips), renamed.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from shared.errors import RobotModelError
from shared.robot.assets import (
    panda_primitive_collision_urdf_path,
    panda_urdf_path,
    resolve_package_uri,
)
from shared.robot.franka_limits import FrankaModel, for_model
from shared.robot.mount import MountConfig, arm_base_positions, base_rpy

ROOT_LINK = "torso"
_GENERATOR_VERSION = 1
_SOURCE_PREFIX = "panda_"
# Source names that get a shorter project name after the side prefix.
_RENAMES = {"panda_hand_tcp": "tcp", "panda_hand_tcp_joint": "tcp_joint"}
_DEFAULT_OUT_DIR = Path(__file__).resolve().parents[2] / "models" / "robot" / "generated"


def _renamed(name: str, prefix: str) -> str:
    if name in _RENAMES:
        return prefix + _RENAMES[name]
    if not name.startswith(_SOURCE_PREFIX):
        raise RobotModelError(f"source URDF element {name!r} lacks prefix {_SOURCE_PREFIX!r}")
    return prefix + name[len(_SOURCE_PREFIX):]


def _absolute_meshes(element: ET.Element, *, visual_stl: bool) -> None:
    """Rewrite every mesh uri below ``element`` to an absolute file path."""
    for mesh in element.iter("mesh"):
        uri = mesh.get("filename", "")
        if visual_stl:
            uri = uri.replace("/meshes/visual/", "/meshes/collision/").replace(".dae", ".stl")
        mesh.set("filename", str(resolve_package_uri(uri)))


def _arm_elements(
    source: ET.Element, primitive: ET.Element | None, prefix: str
) -> list[ET.Element]:
    """Copies of the arm's links and joints, renamed with ``prefix``."""
    primitive_links = (
        {link.get("name"): link for link in primitive.findall("link")} if primitive is not None else {}
    )
    out: list[ET.Element] = []
    for link_src in source.findall("link"):
        link = copy.deepcopy(link_src)
        name = link.get("name", "")
        for visual in link.findall("visual"):
            _absolute_meshes(visual, visual_stl=True)
        if primitive is not None:
            for coll in link.findall("collision"):
                link.remove(coll)
            for coll in primitive_links[name].findall("collision") if name in primitive_links else []:
                link.append(copy.deepcopy(coll))
        for coll in link.findall("collision"):
            _absolute_meshes(coll, visual_stl=False)
        link.set("name", _renamed(name, prefix))
        out.append(link)
    for joint_src in source.findall("joint"):
        joint = copy.deepcopy(joint_src)
        joint.set("name", _renamed(joint.get("name", ""), prefix))
        for tag in ("parent", "child"):
            node = joint.find(tag)
            if node is None:
                raise RobotModelError(f"joint {joint_src.get('name')!r} has no <{tag}>")
            node.set("link", _renamed(node.get("link", ""), prefix))
        mimic = joint.find("mimic")
        if mimic is not None:
            mimic.set("joint", _renamed(mimic.get("joint", ""), prefix))
        out.append(joint)
    return out


def _mount_joint(config: MountConfig, side: str, prefix: str, position: tuple[float, ...]) -> ET.Element:
    joint = ET.Element("joint", name=f"{prefix}mount_joint", type="fixed")
    rpy = base_rpy(config, side)
    ET.SubElement(
        joint,
        "origin",
        xyz=" ".join(f"{v:.9g}" for v in position),
        rpy=" ".join(f"{v:.17g}" for v in rpy),
    )
    ET.SubElement(joint, "parent", link=ROOT_LINK)
    ET.SubElement(joint, "child", link=f"{prefix}link0")
    return joint


def _apply_arm_limits(robot: ET.Element, config: MountConfig) -> None:
    """Write the model's datasheet position and velocity limits into the arm joints
    (the Panda description's kinematics are the FR3's too; only the limits differ)."""
    limits = for_model(config.model)
    joints = {joint.get("name"): joint for joint in robot.findall("joint")}
    for prefix in (config.left_prefix, config.right_prefix):
        for i in range(7):
            limit = joints[f"{prefix}joint{i + 1}"].find("limit")
            limit.set("lower", repr(limits.lower_rad[i]))
            limit.set("upper", repr(limits.upper_rad[i]))
            limit.set("velocity", repr(limits.velocity_rad_s[i]))


def build_urdf_tree(config: MountConfig) -> ET.ElementTree:
    """The bimanual URDF as an element tree (pure: reads only the installed wheel)."""
    try:
        source = ET.parse(panda_urdf_path()).getroot()
        primitive = (
            ET.parse(panda_primitive_collision_urdf_path()).getroot()
            if config.collision == "primitive"
            else None
        )
    except ET.ParseError as exc:
        raise RobotModelError(f"cannot parse the Panda URDF: {exc}") from exc
    robot = ET.Element("robot", name="handover_bimanual_panda")
    mujoco = ET.SubElement(robot, "mujoco")
    # strippath=false keeps our absolute mesh paths; fusestatic=false keeps tcp/torso bodies.
    ET.SubElement(mujoco, "compiler", strippath="false", discardvisual="false", fusestatic="false")
    torso = ET.SubElement(robot, "link", name=ROOT_LINK)
    inertial = ET.SubElement(torso, "inertial")
    ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(inertial, "mass", value="0")
    ET.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
    bases = dict(zip(("left", "right"), arm_base_positions(config)))
    for side, prefix in (("left", config.left_prefix), ("right", config.right_prefix)):
        robot.append(_mount_joint(config, side, prefix, tuple(float(v) for v in bases[side])))
        robot.extend(_arm_elements(source, primitive, prefix))
    if config.model != FrankaModel.PANDA:
        _apply_arm_limits(robot, config)
    ET.indent(robot)
    return ET.ElementTree(robot)


def config_hash(config: MountConfig) -> str:
    """Short stable key of the config, the generator version and the source files."""
    digest = hashlib.sha256()
    digest.update(json.dumps({"v": _GENERATOR_VERSION, **config.as_dict()}, sort_keys=True).encode())
    for path in (panda_urdf_path(), panda_primitive_collision_urdf_path()):
        digest.update(str(path).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def bimanual_urdf(config: MountConfig = MountConfig(), out_dir: Path | None = None) -> Path:
    """Path of the bimanual URDF for ``config``, generating it if not cached.

    The file loads in ``placo.RobotWrapper`` and in ``mujoco.MjModel.from_xml_path``.
    """
    directory = Path(out_dir) if out_dir is not None else _DEFAULT_OUT_DIR
    target = directory / f"bimanual_panda_{config_hash(config)}.urdf"
    if target.is_file():
        return target
    directory.mkdir(parents=True, exist_ok=True)
    tree = build_urdf_tree(config)
    fd, tmp = tempfile.mkstemp(dir=directory, suffix=".urdf.tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            tree.write(handle, encoding="utf-8", xml_declaration=True)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return target
