"""The release rule: open only after the receiver holds with both hands, then stay open."""

import pytest

from shared.errors import ConfigError
from shared.gripper_policy import GripperConfig, GripperPolicy

TRANSFER = (0.1, 0.8, 0.1)
REACH = (0.8, 0.1, 0.1)


def test_opens_after_both_hands_hold_for_the_confirmation_time():
    policy = GripperPolicy(GripperConfig(confirm_s=0.3))
    assert policy.opening_m(time_s=0.0, receiver_holds=(True, True), phase=TRANSFER) == 0.0
    assert policy.opening_m(time_s=0.2, receiver_holds=(True, True), phase=TRANSFER) == 0.0
    assert policy.opening_m(time_s=0.31, receiver_holds=(True, True), phase=TRANSFER) == 0.08


def test_one_hand_is_not_enough_and_a_break_restarts_the_clock():
    policy = GripperPolicy(GripperConfig(confirm_s=0.3))
    assert policy.opening_m(time_s=0.0, receiver_holds=(True, False), phase=TRANSFER) == 0.0
    policy.opening_m(time_s=0.1, receiver_holds=(True, True), phase=TRANSFER)
    policy.opening_m(time_s=0.3, receiver_holds=(False, True), phase=TRANSFER)
    assert policy.opening_m(time_s=0.5, receiver_holds=(True, True), phase=TRANSFER) == 0.0
    assert policy.opening_m(time_s=0.81, receiver_holds=(True, True), phase=TRANSFER) == 0.08


def test_reach_belief_keeps_it_closed_unless_not_required():
    strict = GripperPolicy(GripperConfig(confirm_s=0.0))
    assert strict.opening_m(time_s=1.0, receiver_holds=(True, True), phase=REACH) == 0.0
    lenient = GripperPolicy(GripperConfig(confirm_s=0.0, require_transfer_phase=False))
    assert lenient.opening_m(time_s=1.0, receiver_holds=(True, True), phase=REACH) == 0.08


def test_stays_open_until_reset():
    policy = GripperPolicy(GripperConfig(confirm_s=0.0))
    policy.opening_m(time_s=0.0, receiver_holds=(True, True), phase=TRANSFER)
    assert policy.opening_m(time_s=1.0, receiver_holds=(False, False), phase=REACH) == 0.08
    policy.reset()
    assert policy.opening_m(time_s=2.0, receiver_holds=(False, False), phase=REACH) == 0.0


@pytest.mark.parametrize("kwargs", [{"closed_m": 0.05, "open_m": 0.04}, {"open_m": 0.2}, {"confirm_s": -1}])
def test_bad_configuration_is_refused(kwargs):
    with pytest.raises(ConfigError):
        GripperConfig(**kwargs)
