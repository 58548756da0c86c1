"""A publisher stamps a copy of the message, checking each field it sets (not the whole record again)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from shared.bus.node import _RECEIVED_S, _stamped, received_s
from shared.contract import RobotCommand, decode, encode
from shared.errors import ContractError

COMMAND = RobotCommand(q=[0.1] * 14, gripper=[0.04, 0.04], reached=[True, True], limited=False, inputs={"plan/grip": 3})
STAMPS = {"seq": 7, "stamp": 12.5, "origin": 12.25, "trace": (("ik", 12.4, 12.5),)}


def test_the_stamped_copy_equals_a_full_rebuild_and_leaves_the_original_alone():
    stamped = _stamped(COMMAND, **STAMPS)
    assert stamped == dataclasses.replace(COMMAND, **STAMPS)
    assert (COMMAND.seq, COMMAND.trace) == (0, None)
    assert decode(RobotCommand, encode(stamped)) == stamped


def test_a_received_message_republished_is_no_longer_marked_received():
    received = decode(RobotCommand, encode(COMMAND))
    object.__setattr__(received, _RECEIVED_S, 1.0)
    assert received_s(_stamped(received, **STAMPS)) is None


@pytest.mark.parametrize("bad", [{"stamp": math.nan}, {"origin": math.inf}, {"seq": -1},
                                 {"trace": (("x" * 40, 1.0, 2.0),)}, {"trace": (("ik", math.nan, 2.0),)}])
def test_every_field_the_publisher_sets_is_still_checked(bad):
    with pytest.raises(ContractError):
        _stamped(COMMAND, **{**STAMPS, **bad})
