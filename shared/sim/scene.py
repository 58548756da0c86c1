"""Build the simulated cell from the generated bimanual URDF.

The URDF is the one the IK loads (one source of truth for kinematics); this module only
*adds* what a simulator needs: servos, gravity compensation, a floor, lights and
cameras, the object as a free body, the receiver's hands as mocap bodies, and four
initially inactive weld constraints (robot left/right, receiver left/right -> object)
that the grasp logic switches at run time.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from shared.errors import RobotModelError
from shared.robot import (
    arm_joint_names,
    bimanual_urdf,
    finger_joint_names,
    tcp_frame_names,
    within_arm_exclusions,
)
from shared.sim.config import SimConfig
from shared.objects import HandoverObject, Shape
from shared.overview_camera import OVERVIEW_CAMERA_POS_M, OVERVIEW_CAMERA_TARGET_M
from shared.receiver_palm import RECEIVER_PALM_HALF_M

SIDES = ("left", "right")
OBJECT_BODY = "object"
FLOOR_GEOM = "floor"
CAMERAS = ("front", "side", "top", "overview")

# Where the receiver's hands wait before the first mocap frame: out of reach of
# everything, so an absent receiver cannot touch the object.
RECEIVER_PARK_M = {"left": (2.0, -0.3, 1.0), "right": (2.0, 0.3, 1.0)}


@dataclass(frozen=True)
class SceneIndex:
    """Addresses into the compiled model, resolved once so stepping does no lookups.

    Arrays are ordered like the project's vectors: arm entries left j1..7 then right
    j1..7, per-side entries (left, right).
    """

    arm_qpos_adr: np.ndarray
    arm_dof_adr: np.ndarray
    arm_actuators: np.ndarray
    arm_lower_rad: np.ndarray
    arm_upper_rad: np.ndarray
    finger_qpos_adr: np.ndarray
    mimic_qpos_adr: np.ndarray
    gripper_actuators: np.ndarray
    gripper_max_opening_m: float
    tcp_bodies: np.ndarray
    hand_geoms: tuple[np.ndarray, np.ndarray]
    object_body: int
    object_geom: int
    object_qpos_adr: int
    object_dof_adr: int
    floor_geom: int
    receiver_bodies: np.ndarray
    receiver_mocap: np.ndarray
    receiver_geoms: np.ndarray
    robot_welds: np.ndarray
    receiver_welds: np.ndarray

    def __post_init__(self) -> None:
        arm = ("arm_qpos_adr", "arm_dof_adr", "arm_actuators", "arm_lower_rad", "arm_upper_rad")
        for name in arm:
            if getattr(self, name).shape != (14,):
                raise RobotModelError(f"SceneIndex.{name} must have 14 entries (left j1..7, right j1..7)")
        per_side = (
            "finger_qpos_adr",
            "mimic_qpos_adr",
            "gripper_actuators",
            "tcp_bodies",
            "receiver_bodies",
            "receiver_mocap",
            "robot_welds",
            "receiver_welds",
        )
        for name in per_side:
            if getattr(self, name).shape != (2,):
                raise RobotModelError(f"SceneIndex.{name} must have 2 entries (left, right)")


@dataclass(frozen=True)
class Scene:
    """A compiled cell for one object: the model, its index and the object it holds."""

    model: mujoco.MjModel
    index: SceneIndex
    obj: HandoverObject


def _hand_bodies(prefix: str) -> tuple[str, ...]:
    """Bodies whose contact with the object counts as this hand touching it."""
    return (f"{prefix}hand", f"{prefix}leftfinger", f"{prefix}rightfinger")


def _add_drives(spec: mujoco.MjSpec, config: SimConfig) -> None:
    """Torque-limited position servos with the arm's own gravity compensated.

    Franka's controller compensates the arm's weight internally; MuJoCo's
    ``actgravcomp`` does the same through the actuators, so it counts against the
    87/12 Nm limits read from the URDF. Payload weight is *not* compensated.
    """
    for body in spec.bodies:
        if body.name.startswith((config.mount.left_prefix, config.mount.right_prefix)):
            body.gravcomp = 1.0
    for i, name in enumerate(arm_joint_names(config.mount)):
        joint = spec.joint(name)
        joint.armature = config.arm_armature_kgm2
        joint.actgravcomp = 1
        kp, kv = config.arm_kp_nm_per_rad[i % 7], config.arm_kv_nms_per_rad[i % 7]
        act = spec.add_actuator(name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=kp, kv=kv)
        act.ctrllimited = 1
        act.ctrlrange = joint.range
        act.forcelimited = 1
        act.forcerange = joint.actfrcrange
    for name in finger_joint_names(config.mount):
        joint = spec.joint(name)
        joint.armature = config.gripper_armature_kg
        act = spec.add_actuator(name=f"{name}_servo", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=config.gripper_kp_n_per_m, kv=config.gripper_kv_ns_per_m)
        act.ctrllimited = 1
        act.ctrlrange = joint.range
        act.forcelimited = 1
        act.forcerange = [-config.gripper_force_n, config.gripper_force_n]


def _add_environment(spec: mujoco.MjSpec) -> None:
    """Floor, lights and the named cameras the renderer offers."""
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.75, 0.82, 0.9],
        rgb2=[0.3, 0.35, 0.42],
        width=256,
        height=256,
    )
    world = spec.worldbody
    world.add_geom(
        name=FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.05], rgba=[0.82, 0.82, 0.78, 1.0]
    )
    world.add_light(pos=[0.5, 0.0, 3.0], dir=[0.0, 0.0, -1.0], castshadow=True)
    world.add_light(pos=[2.0, 1.5, 2.0], dir=[-0.6, -0.5, -0.6], castshadow=False)
    # Cameras look at the handover zone, about (0.55, 0, 1.0) m.
    world.add_camera(name="front", pos=[2.2, 0.0, 1.35], xyaxes=[0, 1, 0, -0.2, 0, 1])
    world.add_camera(name="side", pos=[0.55, -2.0, 1.2], xyaxes=[1, 0, 0, 0, 0.1, 1])
    world.add_camera(name="top", pos=[0.55, 0.0, 3.2], xyaxes=[0, 1, 0, -1, 0, 0])
    world.add_camera(name="overview", pos=list(OVERVIEW_CAMERA_POS_M),
                     xyaxes=_look_at(OVERVIEW_CAMERA_POS_M, OVERVIEW_CAMERA_TARGET_M))


def _look_at(pos: tuple[float, ...], target: tuple[float, ...]) -> list[float]:
    """MuJoCo ``xyaxes`` (image right, image up) of a level camera at ``pos`` facing ``target``."""
    forward = np.subtract(target, pos) / np.linalg.norm(np.subtract(target, pos))
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return [*right, *np.cross(right, forward)]


def _add_object(spec: mujoco.MjSpec, obj: HandoverObject, config: SimConfig) -> None:
    """The object as a free body; its geom reports contacts within attach distance.

    MuJoCo (>= 4) lists a pair once its distance is below margin + gap and applies
    force only below margin; margin = 0 and gap = attach_distance_m therefore exposes
    near-contacts to the grasp detection without any force before real contact.
    """
    body = spec.worldbody.add_body(name=OBJECT_BODY, pos=[0.4, 0.0, 1.0])
    body.add_freejoint(name="object_free")
    hx, hy, hz = obj.half_extents_m
    geom_type, size = {
        Shape.BOX: (mujoco.mjtGeom.mjGEOM_BOX, [hx, hy, hz]),
        Shape.CYLINDER: (mujoco.mjtGeom.mjGEOM_CYLINDER, [hx, hz, 0.0]),
        Shape.SPHERE: (mujoco.mjtGeom.mjGEOM_SPHERE, [hx, 0.0, 0.0]),
    }[obj.shape]
    body.add_geom(
        name="object_geom",
        type=geom_type,
        size=size,
        mass=obj.mass_kg,
        friction=[obj.friction, 0.01, 0.001],
        margin=0.0,
        gap=config.attach_distance_m,
        rgba=[0.85, 0.45, 0.15, 1.0],
    )


PALM_SOLREF = (0.05, 1.0)
"""Contact time constant and damping of the receiver's palms: 2.5x MuJoCo's default 0.02 s,
because a person's palm yields where a kinematic box would not (a palm meeting a held book
at the end of a reach squeezed the robot's grip by 2.7-3.9 mm at the default, 1.1-1.7 mm
with this; docs/sim.md)."""


def _add_receiver(spec: mujoco.MjSpec) -> None:
    """The receiver's hands: kinematic (mocap) palms that can push the object, with soft contacts."""
    for side in SIDES:
        body = spec.worldbody.add_body(name=f"receiver_{side}", mocap=True, pos=list(RECEIVER_PARK_M[side]))
        body.add_geom(
            name=f"receiver_{side}_palm",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(RECEIVER_PALM_HALF_M),
            rgba=[0.95, 0.75, 0.6, 1.0],
            solref=list(PALM_SOLREF),
        )


def _add_welds(spec: mujoco.MjSpec, config: SimConfig) -> None:
    """Four inactive welds to the object; the grasp logic sets their pose and switches them."""
    holders = [(f"robot_{s}", tcp) for s, tcp in zip(SIDES, tcp_frame_names(config.mount))]
    holders += [(f"receiver_{s}", f"receiver_{s}") for s in SIDES]
    for name, body in holders:
        spec.add_equality(
            name=f"weld_{name}",
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=body,
            name2=OBJECT_BODY,
            active=False,
            solref=[config.weld_timeconst_s, 1.0],
        )


def _exclude_within_arm_pairs(spec: mujoco.MjSpec, config: SimConfig) -> None:
    """MuJoCo skips parent/child pairs only below a moving body; the SRDF list covers the rest."""
    known = {body.name for body in spec.bodies}
    for a, b in within_arm_exclusions(config.mount):
        if a in known and b in known:
            spec.add_exclude(bodyname1=a, bodyname2=b)


def _ids(model: mujoco.MjModel, kind: mujoco.mjtObj, names: list[str]) -> np.ndarray:
    ids = np.array([mujoco.mj_name2id(model, kind, n) for n in names], dtype=int)
    if np.any(ids < 0):
        missing = [n for n, i in zip(names, ids) if i < 0]
        raise RobotModelError(f"compiled scene lacks {kind.name} {missing}")
    return ids


def _geoms_of(model: mujoco.MjModel, bodies: tuple[str, ...]) -> np.ndarray:
    """Colliding geoms attached to ``bodies``."""
    body_ids = _ids(model, mujoco.mjtObj.mjOBJ_BODY, list(bodies))
    mask = np.isin(model.geom_bodyid, body_ids) & ((model.geom_contype | model.geom_conaffinity) != 0)
    return np.flatnonzero(mask)


def _mimic_joints(model: mujoco.MjModel, driven: np.ndarray) -> np.ndarray:
    """The finger joint that the URDF's <mimic> couples to each driven finger joint."""
    mimics = []
    for joint in driven:
        found = [
            int(model.eq_obj1id[e])
            for e in range(model.neq)
            if model.eq_type[e] == mujoco.mjtEq.mjEQ_JOINT and model.eq_obj2id[e] == joint
        ]
        if len(found) != 1:
            name = model.joint(joint).name
            raise RobotModelError(f"finger joint {name!r} needs exactly one mimic joint, got {found}")
        mimics.append(found[0])
    return np.array(mimics, dtype=int)


def _index(model: mujoco.MjModel, config: SimConfig) -> SceneIndex:
    arm = list(arm_joint_names(config.mount))
    fingers = list(finger_joint_names(config.mount))
    arm_j = _ids(model, mujoco.mjtObj.mjOBJ_JOINT, arm)
    finger_j = _ids(model, mujoco.mjtObj.mjOBJ_JOINT, fingers)
    prefixes = (config.mount.left_prefix, config.mount.right_prefix)
    obj_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    obj_joint = int(model.body_jntadr[obj_body])
    receiver_bodies = _ids(model, mujoco.mjtObj.mjOBJ_BODY, [f"receiver_{s}" for s in SIDES])
    return SceneIndex(
        arm_qpos_adr=model.jnt_qposadr[arm_j].copy(),
        arm_dof_adr=model.jnt_dofadr[arm_j].copy(),
        arm_actuators=_ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, [f"{n}_servo" for n in arm]),
        arm_lower_rad=model.jnt_range[arm_j, 0].copy(),
        arm_upper_rad=model.jnt_range[arm_j, 1].copy(),
        finger_qpos_adr=model.jnt_qposadr[finger_j].copy(),
        mimic_qpos_adr=model.jnt_qposadr[_mimic_joints(model, finger_j)].copy(),
        gripper_actuators=_ids(model, mujoco.mjtObj.mjOBJ_ACTUATOR, [f"{n}_servo" for n in fingers]),
        # Both fingers travel the driven joint's range (the second mimics the first).
        gripper_max_opening_m=float(2.0 * model.jnt_range[finger_j[0], 1]),
        tcp_bodies=_ids(model, mujoco.mjtObj.mjOBJ_BODY, list(tcp_frame_names(config.mount))),
        hand_geoms=(_geoms_of(model, _hand_bodies(prefixes[0])), _geoms_of(model, _hand_bodies(prefixes[1]))),
        object_body=obj_body,
        object_geom=int(_ids(model, mujoco.mjtObj.mjOBJ_GEOM, ["object_geom"])[0]),
        object_qpos_adr=int(model.jnt_qposadr[obj_joint]),
        object_dof_adr=int(model.jnt_dofadr[obj_joint]),
        floor_geom=int(_ids(model, mujoco.mjtObj.mjOBJ_GEOM, [FLOOR_GEOM])[0]),
        receiver_bodies=receiver_bodies,
        receiver_mocap=model.body_mocapid[receiver_bodies].copy(),
        receiver_geoms=_ids(model, mujoco.mjtObj.mjOBJ_GEOM, [f"receiver_{s}_palm" for s in SIDES]),
        robot_welds=_ids(model, mujoco.mjtObj.mjOBJ_EQUALITY, [f"weld_robot_{s}" for s in SIDES]),
        receiver_welds=_ids(model, mujoco.mjtObj.mjOBJ_EQUALITY, [f"weld_receiver_{s}" for s in SIDES]),
    )


def build_spec(config: SimConfig, obj: HandoverObject) -> mujoco.MjSpec:
    """The editable cell: the generated URDF plus everything the simulator adds."""
    urdf = bimanual_urdf(config.mount, config.urdf_dir)
    try:
        spec = mujoco.MjSpec.from_file(str(urdf))
    except Exception as exc:  # MuJoCo raises a bare ValueError with the parser message
        raise RobotModelError(f"MuJoCo cannot load {urdf}: {exc}") from exc
    spec.modelname = f"handover_cell_{obj.name}"
    spec.option.timestep = config.timestep_s
    # implicitfast integrates the servos' damping implicitly: stiff drives stay stable.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.visual.global_.offwidth = 1920
    spec.visual.global_.offheight = 1080
    _add_drives(spec, config)
    _add_environment(spec)
    _add_object(spec, obj, config)
    _add_receiver(spec)
    _add_welds(spec, config)
    _exclude_within_arm_pairs(spec, config)
    return spec


def build_scene(config: SimConfig, obj: HandoverObject) -> Scene:
    """Compile the cell for ``obj`` and resolve the addresses the simulator needs."""
    spec = build_spec(config, obj)
    try:
        model = spec.compile()
    except Exception as exc:  # compile errors arrive as ValueError with MuJoCo's message
        raise RobotModelError(f"cannot compile the simulated cell: {exc}") from exc
    return Scene(model=model, index=_index(model, config), obj=obj)
