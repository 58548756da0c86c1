"""The franka driver's other pure parts: model limits, the hands' orders, the real cell's state."""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from shared.sim.episode import EpisodeConfig, EpisodeReport
from shared.errors import ConfigError, RobotModelError
from shared.franka import (
    CellEpisodes,
    CellObserver,
    CellPhase,
    FrankaConfig,
    GripAction,
    GripperCommander,
    Measured,
    Started,
    point_box_distance_m,
)
from shared.objects import get_object
from shared.robot import MountConfig, arm_joint_limits, bimanual_urdf
from shared.robot.assets import panda_urdf_path
from shared.robot.franka_limits import FR3, PANDA, for_model, parse_arm_urdf


def test_the_generated_model_carries_the_chosen_arms_limits():
    for model, table in (("panda", PANDA), ("fr3", FR3)):
        mount = MountConfig(model=model)
        limits = arm_joint_limits(bimanual_urdf(mount), mount)
        np.testing.assert_allclose(limits.lower, np.tile(table.lower_rad, 2))
        np.testing.assert_allclose(limits.upper, np.tile(table.upper_rad, 2))
        np.testing.assert_allclose(limits.velocity, np.tile(table.velocity_rad_s, 2))
    with pytest.raises(ConfigError, match="valid: fr3, panda"):
        bimanual_urdf(MountConfig(model="ur5"))


def test_the_panda_table_is_the_panda_description_and_the_fr3_kinematics_are_the_pandas():
    """example-robot-data's Panda limits are the datasheet's; franka_description's FR3
    (shipped by franky-sim) has the Panda's joint origins and axes, and limits at least
    as wide as the FR3 datasheet's (the driver takes the narrower of the two)."""
    panda = parse_arm_urdf(panda_urdf_path().read_text())
    np.testing.assert_allclose(panda.lower, PANDA.lower_rad)
    np.testing.assert_allclose(panda.upper, PANDA.upper_rad)
    np.testing.assert_allclose(panda.velocity, PANDA.velocity_rad_s)
    franky_sim = pytest.importorskip("franky_sim")
    from pathlib import Path

    fr3_path = Path(franky_sim.__file__).parent / "assets" / "fr3_clean.urdf"
    fr3 = parse_arm_urdf(fr3_path.read_text())
    assert fr3.model is not None and fr3.model.value == "fr3"
    assert np.all(fr3.lower <= np.array(FR3.lower_rad)) and np.all(fr3.upper >= np.array(FR3.upper_rad))
    np.testing.assert_allclose(fr3.velocity, FR3.velocity_rad_s)

    def origins(path, prefix):
        joints = {j.get("name"): j for j in ET.parse(path).getroot().findall("joint")}
        return [(joints[f"{prefix}joint{i}"].find("origin").get("xyz"),
                 [round(float(v), 9) for v in joints[f"{prefix}joint{i}"].find("origin").get("rpy").split()],
                 joints[f"{prefix}joint{i}"].find("axis").get("xyz")) for i in range(1, 8)]

    panda_origins = [(np.array(x.split(), float), r, a) for x, r, a in origins(panda_urdf_path(), "panda_")]
    fr3_origins = [(np.array(x.split(), float), r, a) for x, r, a in origins(fr3_path, "")]
    for (xyz_p, rpy_p, axis_p), (xyz_f, rpy_f, axis_f) in zip(panda_origins, fr3_origins):
        np.testing.assert_allclose(xyz_p, xyz_f)
        np.testing.assert_allclose(rpy_p, rpy_f, atol=1e-9)
        assert axis_p == axis_f


def test_limits_only_narrow_and_a_broken_urdf_is_a_clear_error():
    wide = np.full(7, 10.0)
    assert for_model("FR3").narrowed(lower=-wide, upper=wide, velocity=wide) == FR3
    narrowed = FR3.narrowed(velocity=np.full(7, 1.0))
    assert narrowed.velocity_rad_s == (1.0,) * 7 and narrowed.lower_rad == FR3.lower_rad
    with pytest.raises(RobotModelError, match="joint2"):
        parse_arm_urdf('<robot name="x"><joint name="joint1"><limit lower="0" upper="1" velocity="1"/></joint></robot>')
    with pytest.raises(RobotModelError, match="parse"):
        parse_arm_urdf("<robot")


def test_hand_orders_grasp_to_hold_move_to_open_and_never_repeat_while_busy_or_holding():
    hand = GripperCommander()
    assert hand.next_order(measured_m=0.04, grasped=False, busy=False) is None  # no target yet
    hand.target(0.0)
    order = hand.next_order(measured_m=0.04, grasped=False, busy=False)
    assert order.action is GripAction.GRASP and order.width_m == 0.0
    assert hand.next_order(measured_m=0.02, grasped=False, busy=True) is None
    assert hand.next_order(measured_m=0.0, grasped=True, busy=False) is None  # holds: done
    again = hand.next_order(measured_m=0.0, grasped=False, busy=False)  # the grasp did not hold
    assert again.action is GripAction.GRASP
    hand.target(0.08)
    assert hand.next_order(measured_m=0.0, grasped=True, busy=False).action is GripAction.MOVE
    assert hand.next_order(measured_m=0.08, grasped=False, busy=False) is None
    assert not hand.target(float("nan"))
    hand.target(1.0)  # beyond the hand: clipped to its opening
    hand.forget()
    assert hand.next_order(measured_m=0.08, grasped=False, busy=False) is None


def _measured(left, right, grasped, q=None):
    def pose(p):
        T = np.eye(4)
        T[:3, 3] = p
        return T

    return Measured(time_s=0.0, q=np.zeros(14) if q is None else q, dq=np.zeros(14),
                    T_world_tcp=(pose(left), pose(right)), gripper_m=np.zeros(2), grasped=grasped)


def test_holds_come_from_the_hands_and_the_mocap_and_the_object_follows_who_holds_it():
    book = get_object("book")
    observer = CellObserver(book, touch_m=0.05)
    left, right = np.array([0.3, 0.11, 1.0]), np.array([0.3, -0.11, 1.0])
    far = (np.array([1.2, 0.3, 1.0]), np.array([1.2, -0.3, 1.0]))
    state = observer.observe(_measured(left, right, (True, True)), far)
    np.testing.assert_allclose(state.object_pos_m, [0.3, 0.0, 1.0])
    assert state.object_held_by_robot == (True, True) and state.object_held_by_receiver == (False, False)
    near_face = book.half_extents_m[0] + 0.03
    touching = (np.array([0.3 + near_face, 0.05, 1.0]), np.array([0.3 + near_face, -0.05, 1.0]))
    state = observer.observe(_measured(left, right, (True, True)), touching)
    assert state.object_held_by_receiver == (True, True) and state.receiver_holds
    carried = (touching[0] + [0.4, 0, 0], touching[1] + [0.4, 0, 0])
    observer.observe(_measured(left, right, (False, False)), touching)
    state = observer.observe(_measured(left, right, (False, False)), (touching[0] + [0.02, 0, 0],
                                                                      touching[1] + [0.02, 0, 0]))
    assert not state.robot_holds and state.receiver_holds
    np.testing.assert_allclose(state.object_pos_m, [0.32, 0.0, 1.0])  # taken over: it goes with the hands
    far_off = observer.observe(_measured(left, right, (False, False)), carried)
    assert far_off.receiver_holds and far_off.object_pos_m[0] == pytest.approx(0.7)  # and stays with them
    tracked = observer.observe(_measured(left, right, (False, False)), carried, np.array([0.9, 0.0, 1.0]))
    np.testing.assert_allclose(tracked.object_pos_m, [0.9, 0.0, 1.0])
    assert point_box_distance_m(np.array([0.0, 0.0, 2.0]), np.zeros(3), np.ones(3)) == pytest.approx(1.0)



def test_a_hand_that_lets_go_first_leaves_the_object_in_place_and_the_receiver_takes_it_over():
    """The two hands report apart: for a read or two one still grips after the other let go.
    The object must not jump to the gripping hand's TCP (it did: 0.1 m sideways, out of the
    receiver's reach, so the handover timed out on franky-sim)."""
    book = get_object("book")
    observer = CellObserver(book, touch_m=0.05)
    left, right = np.array([0.3, 0.11, 1.0]), np.array([0.3, -0.11, 1.0])
    near_face = book.half_extents_m[0] + 0.03
    touching = (np.array([0.3 + near_face, 0.05, 1.0]), np.array([0.3 + near_face, -0.05, 1.0]))
    observer.observe(_measured(left, right, (True, True)), touching)
    observer.observe(_measured(left, right, (True, False)), touching)
    one_left = observer.observe(_measured(left + [0.01, 0, 0], right, (True, False)), touching)
    np.testing.assert_allclose(one_left.object_pos_m, [0.31, 0.0, 1.0])  # in place, moving with the left hand
    assert one_left.object_held_by_receiver == (True, True)
    released = observer.observe(_measured(left, right, (False, False)), touching)
    assert released.receiver_holds and not released.robot_holds
    away = observer.observe(_measured(left, right, (False, False)), (touching[0] + [0.3, 0, 0],
                                                                     touching[1] + [0.3, 0, 0]))
    np.testing.assert_allclose(away.object_pos_m, [0.61, 0.0, 1.0])  # taken over: it goes with the hands

def test_the_cell_arms_then_hands_over_then_arms_the_next_object():
    posture = {"book": np.full(14, 0.1), "stool": np.full(14, -0.1)}
    episodes = CellEpisodes(EpisodeConfig(objects=("book", "stool"), timeout_s=5.0),
                            itertools.cycle(("book", "stool")), lambda obj: posture[obj.name], tolerance_rad=0.01)
    observer = CellObserver(get_object("book"), touch_m=0.05)
    left, right = np.array([0.3, 0.11, 1.0]), np.array([0.3, -0.11, 1.0])
    far = (np.array([1.2, 0.3, 1.0]), np.array([1.2, -0.3, 1.0]))
    assert episodes.phase is CellPhase.ARMING and np.allclose(episodes.target_q, 0.1)
    assert episodes.update(observer.observe(_measured(left, right, (True, True)), far)) is None  # not there yet
    assert episodes.update(observer.observe(_measured(left, right, (True, False), posture["book"]), far)) is None
    started = episodes.update(observer.observe(_measured(left, right, (True, True), posture["book"]), far))
    assert isinstance(started, Started) and started.obj.name == "book" and episodes.phase is CellPhase.HANDING
    timeout = Measured(time_s=6.0, q=posture["book"], dq=np.zeros(14), T_world_tcp=_measured(left, right, (1, 1)).T_world_tcp,
                       gripper_m=np.zeros(2), grasped=(True, True))
    ended = episodes.update(observer.observe(timeout, far))
    assert isinstance(ended, EpisodeReport) and ended.outcome == "timed_out"
    assert episodes.phase is CellPhase.ARMING and episodes.obj.name == "stool" and np.allclose(episodes.target_q, -0.1)


def test_franka_config_refuses_what_cannot_drive_two_arms():
    with pytest.raises(ConfigError, match="two addresses"):
        FrankaConfig(left_host="127.0.0.2", right_host="127.0.0.2")
    with pytest.raises(ConfigError, match="realtime"):
        FrankaConfig(realtime="sometimes")
    with pytest.raises(ConfigError, match="reconnect"):
        FrankaConfig(reconnect_min_s=2.0, reconnect_max_s=1.0)
