"""The planner services' limits come from ``planning.*`` and the announced object."""

import pytest

from services.planning import PlanningConfig, _for_object, plan_limits
from shared.config import load_config, section
from shared.errors import ConfigError


def test_defaults_come_from_the_shipped_config():
    config = section(load_config(), "planning", PlanningConfig)
    limits = config.limits()
    assert (limits.max_lead_m, limits.max_accel_mps2, limits.approach_time_s) == (0.01, 4.0, 0.1)


def test_limits_can_be_switched_off_and_bad_values_are_config_errors():
    off = section(load_config(overrides=["planning.max_accel_mps2=null", "planning.approach_time_s=null"]),
                  "planning", PlanningConfig)
    assert off.limits().max_accel_mps2 is None and off.limits().approach_time_s is None
    for override in ("planning.approach_time_s=0", "planning.plan_lead_m=-0.01", "planning.hand_contact_offset_m=1"):
        with pytest.raises(ConfigError, match="planning"):
            section(load_config(overrides=[override]), "planning", PlanningConfig)


def test_contact_point_is_half_the_announced_depth_plus_the_hand_offset():
    config = PlanningConfig(hand_contact_offset_m=0.045)
    base = plan_limits(load_config())
    assert _for_object(base, {"object": "book", "depth_m": 0.2}, config)[1] == pytest.approx(0.145)
    assert _for_object(base, {"object": "book"}, config) == (base, None)  # no depth: no approach limit
    assert _for_object(base, None, config) == (base, None)


def test_workspace_comes_from_grip_and_keeps_a_deep_object_clear_of_the_arms():
    tree = load_config()
    limits = plan_limits(tree)
    (left_lower, _), (right_lower, _) = limits.workspace_m
    assert left_lower[0] == right_lower[0] == pytest.approx(0.15)  # grip.*_lower_m
    assert left_lower[2] == pytest.approx(0.5)  # grip.z_min_m is the floor
    config = PlanningConfig(object_clearance_m=0.08)
    stool, _ = _for_object(limits, {"object": "stool", "depth_m": 0.3}, config)
    assert [box[0][0] for box in stool.workspace_m] == pytest.approx([0.23, 0.23])
    book, _ = _for_object(limits, {"object": "book", "depth_m": 0.17}, config)
    assert [box[0][0] for box in book.workspace_m] == pytest.approx([0.165, 0.165])
    assert _for_object(limits, {"object": "book"}, config)[0] is limits
