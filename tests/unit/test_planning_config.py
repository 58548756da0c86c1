"""The planner services' limits come from ``planning.*`` and the announced object."""

import pytest

from shared.config import load_config, section
from shared.contract import HandoverStart, HandoverStartDetail
from shared.errors import ConfigError
from shared.planning import PlanningConfig, handover_limits, plan_limits


def _start(name: str, depth_m: float) -> HandoverStart:
    return HandoverStart(detail=HandoverStartDetail(index=0, object=name, grip_width_m=0.24, shape="box",
                                                    depth_m=depth_m, width_m=0.24, height_m=0.04))


def test_defaults_come_from_the_shipped_config():
    config = section(load_config(), "planning", PlanningConfig)
    limits = config.limits()
    assert (limits.max_lead_m, limits.max_accel_mps2, limits.approach_time_s) == (0.05, 4.0, 0.1)


def test_limits_can_be_switched_off_and_bad_values_are_config_errors():
    off = section(load_config(overrides=["planning.max_accel_mps2=null", "planning.approach_time_s=null"]),
                  "planning", PlanningConfig)
    assert off.limits().max_accel_mps2 is None and off.limits().approach_time_s is None
    for override in ("planning.approach_time_s=0", "planning.plan_lead_m=-0.01", "planning.hand_contact_offset_m=1"):
        with pytest.raises(ConfigError, match="planning"):
            section(load_config(overrides=[override]), "planning", PlanningConfig)


def test_the_giver_stature_the_robot_stands_in_for_is_checked():
    from shared.stages.planning import HsmmServiceConfig

    assert section(load_config(), "hsmm", HsmmServiceConfig).giver_height_m is None  # the model's
    assert section(load_config(overrides=["hsmm.giver_height_m=1.6"]), "hsmm", HsmmServiceConfig).giver_height_m == 1.6
    with pytest.raises(ConfigError, match="giver_height_m"):
        section(load_config(overrides=["hsmm.giver_height_m=160"]), "hsmm", HsmmServiceConfig)


def test_contact_point_is_half_the_announced_depth_plus_the_hand_offset():
    config = PlanningConfig(hand_contact_offset_m=0.045)
    base = plan_limits(load_config())
    assert handover_limits(base, _start("book", 0.2), config)[1] == pytest.approx(0.145)
    assert handover_limits(base, None, config) == (base, None)  # nothing announced: no approach limit


def test_workspace_comes_from_grip_and_keeps_a_deep_object_clear_of_the_arms():
    tree = load_config()
    limits = plan_limits(tree)
    (left_lower, _), (right_lower, _) = limits.workspace_m
    assert left_lower[0] == right_lower[0] == pytest.approx(0.15)  # grip.*_lower_m
    assert left_lower[2] == pytest.approx(0.5)  # grip.z_min_m is the floor
    config = PlanningConfig(object_clearance_m=0.08)
    stool, _ = handover_limits(limits, _start("stool", 0.3), config)
    assert [box[0][0] for box in stool.workspace_m] == pytest.approx([0.23, 0.23])
    book, _ = handover_limits(limits, _start("book", 0.17), config)
    assert [box[0][0] for box in book.workspace_m] == pytest.approx([0.165, 0.165])
    assert handover_limits(limits, None, config)[0] is limits


def test_a_planner_keeps_one_set_of_limits_per_handover():
    from shared.planning import BaselinePlanner

    tree = load_config()
    base = plan_limits(tree)
    planner = BaselinePlanner(50.0, limits=base)
    stool, _ = handover_limits(base, _start("stool", 0.3), section(tree, "planning", PlanningConfig))
    planner.reset(stool)
    assert planner.limits is stool
    with pytest.raises(AttributeError):
        planner.limits = base  # only reset starts a handover with other limits
    planner.reset()
    assert planner.limits is base
