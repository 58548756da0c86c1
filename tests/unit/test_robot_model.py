"""The generated bimanual model, checked by loading it in both real consumers."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import placo
import pytest

from shared.errors import ConfigError
from shared.robot import (
    MountConfig,
    arm_base_positions,
    arm_joint_limits,
    arm_joint_names,
    bimanual_urdf,
    build_urdf_tree,
    finger_joint_limits,
    mirror_arm,
    rest_posture,
    tcp_frame_names,
    within_arm_exclusions,
)


@pytest.fixture(scope="module")
def urdf() -> Path:
    return bimanual_urdf()


def _mujoco_model(urdf: Path) -> mujoco.MjModel:
    spec = mujoco.MjSpec.from_file(str(urdf))
    for a, b in within_arm_exclusions():
        spec.add_exclude(bodyname1=a, bodyname2=b)
    return spec.compile()


def _mujoco_tcps(model: mujoco.MjModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    data = mujoco.MjData(model)
    for name, value in zip(arm_joint_names(), q):
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_forward(model, data)
    left, right = (data.body(f).xpos.copy() for f in tcp_frame_names())
    return left, right, int(data.ncon)


def test_names_and_limits(urdf: Path) -> None:
    names = arm_joint_names()
    assert len(names) == 14
    assert names[:7] == tuple(f"left_joint{i}" for i in range(1, 8))
    assert names[7:] == tuple(f"right_joint{i}" for i in range(1, 8))
    limits = arm_joint_limits(urdf)
    assert limits.lower[3] == pytest.approx(-3.0718) and limits.upper[5] == pytest.approx(3.7525)
    assert np.all(limits.velocity[:4] == 2.175) and np.all(limits.velocity[4:7] == 2.61)
    assert np.allclose(limits.lower[:7], limits.lower[7:])
    assert np.allclose(finger_joint_limits(urdf).upper, [0.04, 0.04])


def test_loads_in_mujoco_with_tcp_frames_and_no_rest_contacts(urdf: Path) -> None:
    model = _mujoco_model(urdf)
    hinge_names = [model.joint(i).name for i in range(model.njnt) if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert hinge_names == list(arm_joint_names())
    assert model.nmesh > 0
    left, right, ncon = _mujoco_tcps(model, rest_posture())
    assert ncon == 0
    assert left[0] == pytest.approx(right[0]) and left[1] == pytest.approx(-right[1])


def test_loads_in_placo_and_agrees_with_mujoco(urdf: Path) -> None:
    robot = placo.RobotWrapper(str(urdf), placo.Flags.ignore_collisions)
    frames = set(robot.frame_names())
    assert set(tcp_frame_names()) <= frames
    model = _mujoco_model(urdf)
    rng = np.random.default_rng(3)
    limits = arm_joint_limits(urdf)
    for _ in range(5):
        q = rng.uniform(limits.lower, limits.upper)
        for name, value in zip(arm_joint_names(), q):
            robot.set_joint(name, float(value))
        robot.update_kinematics()
        mj_left, mj_right, _ = _mujoco_tcps(model, q)
        assert np.allclose(robot.get_T_world_frame("left_tcp")[:3, 3], mj_left, atol=1e-9)
        assert np.allclose(robot.get_T_world_frame("right_tcp")[:3, 3], mj_right, atol=1e-9)


@pytest.mark.parametrize("mount", [MountConfig(), MountConfig(base_height_m=1.0, base_spacing_m=0.7,
                                                                 left_base_rpy_rad=(0.0, 0.0, 0.3))])
def test_bases_where_configured(mount: MountConfig, tmp_path: Path) -> None:
    path = bimanual_urdf(mount, out_dir=tmp_path)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    for link, expected in zip(("left_link0", "right_link0"), arm_base_positions(mount)):
        assert np.allclose(data.oMf[model.getFrameId(link)].translation, expected, atol=1e-12)
    left_z = data.oMf[model.getFrameId("left_link0")].rotation[:, 2]
    right_z = data.oMf[model.getFrameId("right_link0")].rotation[:, 2]
    assert np.allclose(right_z, left_z * np.array([1.0, -1.0, 1.0]), atol=1e-12)


def test_generation_deterministic_and_regenerated(tmp_path: Path) -> None:
    first = bimanual_urdf(out_dir=tmp_path / "a")
    second = bimanual_urdf(out_dir=tmp_path / "b")
    assert first.name == second.name and first.read_bytes() == second.read_bytes()
    content = first.read_bytes()
    first.unlink()
    assert bimanual_urdf(out_dir=tmp_path / "a").read_bytes() == content
    assert bimanual_urdf(MountConfig(base_height_m=1.2), out_dir=tmp_path / "a").name != first.name


def test_mesh_paths_absolute_and_stl() -> None:
    root = build_urdf_tree(MountConfig(collision="mesh")).getroot()
    meshes = [m.get("filename", "") for m in root.iter("mesh")]
    assert meshes and all(Path(m).is_absolute() and Path(m).is_file() and m.endswith(".stl") for m in meshes)
    assert ET.tostring(root).count(b"package://") == 0


def test_rest_posture_mirror() -> None:
    q = rest_posture()
    assert np.allclose(mirror_arm(q[:7]), q[7:]) and np.allclose(mirror_arm(mirror_arm(q[:7])), q[:7])


@pytest.mark.parametrize(
    "kwargs",
    [{"base_height_m": math.nan}, {"base_spacing_m": 0.0}, {"left_prefix": "x_", "right_prefix": "x_"},
     {"collision": "voxels"}, {"left_base_rpy_rad": (0.0, math.inf, 0.0)}],
)
def test_mount_config_rejects(kwargs: dict[str, object]) -> None:
    with pytest.raises(ConfigError):
        MountConfig(**kwargs)  # type: ignore[arg-type]
