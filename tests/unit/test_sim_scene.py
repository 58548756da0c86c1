"""The compiled cell: built from the generated bimanual URDF plus what the simulator adds."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from shared.errors import ConfigError
from shared.robot import MountConfig, arm_joint_names, bimanual_urdf
from shared.sim import MAX_TIMESTEP_S, SimConfig, Simulator, build_scene, get_object, object_names


@pytest.fixture(scope="module")
def scene():
    return build_scene(SimConfig(), get_object("dishes"))


def test_scene_has_fourteen_arm_and_two_gripper_servos(scene) -> None:
    model = scene.model
    assert model.nu == 16
    assert scene.index.arm_actuators.shape == (14,)
    assert scene.index.gripper_actuators.shape == (2,)
    assert model.opt.timestep <= MAX_TIMESTEP_S
    names = [model.actuator(int(i)).name for i in scene.index.arm_actuators]
    assert names == [f"{n}_servo" for n in arm_joint_names(SimConfig().mount)]


def test_servo_torque_limits_are_the_panda_ones(scene) -> None:
    limits = scene.model.actuator_forcerange[scene.index.arm_actuators, 1]
    np.testing.assert_allclose(limits, [87, 87, 87, 87, 12, 12, 12] * 2)
    assert np.all(scene.model.actuator_gainprm[scene.index.arm_actuators, 0] >= 2000)


def test_scene_kinematics_equal_the_ik_model(scene) -> None:
    """The IK loads the default (primitive-collision) URDF; the sim's mesh flavour of the same
    mount must put the TCPs at exactly the same place for the same q."""
    plain = mujoco.MjModel.from_xml_path(str(bimanual_urdf(MountConfig())))
    q = np.linspace(-0.5, 0.5, 14) + np.array([0, 0, 0, -1.5, 0, 1.5, 0] * 2)
    poses = []
    for model in (scene.model, plain):
        data = mujoco.MjData(model)
        for name, value in zip(arm_joint_names(SimConfig().mount), q):
            data.qpos[model.jnt_qposadr[model.joint(name).id]] = value
        mujoco.mj_kinematics(model, data)
        poses.append(np.concatenate([data.body(b).xpos for b in ("left_tcp", "right_tcp")]))
    np.testing.assert_allclose(poses[0], poses[1], atol=1e-12)


def test_welds_start_inactive_and_receiver_hands_are_mocap(scene) -> None:
    model = scene.model
    welds = np.concatenate([scene.index.robot_welds, scene.index.receiver_welds])
    assert np.all(model.eq_type[welds] == mujoco.mjtEq.mjEQ_WELD)
    assert not np.any(model.eq_active0[welds])
    assert model.nmocap == 2
    assert np.all(model.geom_contype[scene.index.receiver_geoms] > 0)


@pytest.mark.parametrize("name", object_names())
def test_holding_start_has_no_contact_except_hands_on_the_object(name: str) -> None:
    """Arms never touch themselves, each other or the floor at the holding posture."""
    sim = Simulator()
    sim.reset(name)
    model, data, index = sim.model, sim.data, sim.scene.index
    pairs = data.contact.geom[: data.ncon]
    active = data.contact.dist[: data.ncon] < 0.0
    hand_geoms = np.concatenate(index.hand_geoms)
    for (g1, g2), penetrating in zip(pairs, active):
        if penetrating:
            other = g2 if g1 == index.object_geom else g1
            assert index.object_geom in (g1, g2), (model.geom(g1).name, model.geom(g2).name)
            assert other in hand_geoms


def test_timestep_above_the_physics_limit_is_refused() -> None:
    with pytest.raises(ConfigError, match="1 kHz"):
        SimConfig(timestep_s=0.002)
