"""grip and ik on a live bus: plan/hands in, plan/grip and robot/command out."""

from __future__ import annotations

import time

import numpy as np
import pytest

from shared.bus import BusConfig, Node
from services.cli.demo.cell import wait_for_services
from shared.contract import (
    GripPlan,
    HandPair,
    HandsPlan,
    ObjectPose,
    RobotCommand,
    RobotState,
)
from shared.kinematics import BimanualIK
from shared.robot import arm_joint_limits, bimanual_urdf, rest_posture

pytestmark = pytest.mark.integration


def _state(q: np.ndarray, ik: BimanualIK) -> RobotState:
    left, right = ik.tcp_positions(q)
    return RobotState(
        q=q.tolist(),
        hands=HandPair(left=left.tolist(), right=right.tolist()),
        gripper=[0.0, 0.0],
        object=ObjectPose(position=((left + right) / 2).tolist(), quat_wxyz=[1, 0, 0, 0]),
        held_by_robot=[True, True],
        held_by_receiver=[False, False],
    )


def _wait_for(node: Node, message_type, timeout_s: float = 30.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        received = node.receive(timeout_s=0.2)
        if received is not None and isinstance(received.message, message_type):
            return received.message
    raise AssertionError(f"no {message_type.__name__} within {timeout_s} s")


def _answers_to(node: Node, origin: float, kinds: tuple[type, ...], timeout_s: float = 30.0) -> dict[type, object]:
    """One message of each of ``kinds`` descending from the frame ``origin``, in whatever
    order they arrive: the keys are separate subscriptions, so a command can be delivered
    before the grip plan it came from (waiting for the plan first then dropped the command)."""
    found: dict[type, object] = {}
    deadline = time.monotonic() + timeout_s
    while len(found) < len(kinds) and time.monotonic() < deadline:
        received = node.receive(timeout_s=0.2)
        if received is not None and isinstance(received.message, kinds) and received.message.origin == origin:
            found.setdefault(type(received.message), received.message)
    missing = [kind.__name__ for kind in kinds if kind not in found]
    if missing:
        raise AssertionError(f"no {', '.join(missing)} within {timeout_s} s")
    return found


def test_grip_and_ik_services_turn_hand_plans_into_safe_commands(cell):
    cell.service("grip")
    cell.service("ik")
    ik = BimanualIK()
    limits = arm_joint_limits(bimanual_urdf())
    q = rest_posture()
    state = _state(q, ik)
    start_left, start_right = np.array(state.hands.left), np.array(state.hands.right)
    width_m = np.linalg.norm(start_left - start_right)
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,))
    commands, grips = [], []
    with Node("probe", config) as node:
        node.subscribe(GripPlan)
        node.subscribe(RobotCommand)
        publish_state = node.publisher(RobotState)
        publish_plan = node.publisher(HandsPlan)
        wait_for_services(node.session, cell.cell, ["grip", "ik"])  # solvers built
        time.sleep(0.5)  # the token is declared just before the service subscribes
        for i in range(40):
            publish_state.put(_state(q, ik))
            time.sleep(0.02)
            # a prediction that moves forward and would stretch the grip by 2 cm per step
            drift = np.array([0.005 * i, 0.0, 0.0])
            plan = publish_plan.put(
                HandsPlan(
                    left=(start_left + drift + [0, 0.01 * i, 0]).tolist(),
                    right=(start_right + drift - [0, 0.01 * i, 0]).tolist(),
                    phase=[0.9, 0.05, 0.05],
                    controller="hsmm",
                )
            )
            answers = _answers_to(node, plan.origin, (GripPlan, RobotCommand))
            grip, command = answers[GripPlan], answers[RobotCommand]
            grips.append(grip)
            commands.append(command)
            q = np.array(command.q)
    widths = [np.linalg.norm(np.subtract(g.left, g.right)) for g in grips]
    assert np.max(np.abs(np.array(widths) - width_m)) < 1e-4
    assert all(g.status in ("closed_form", "qp", "qp_kept_grip") for g in grips)
    qs = np.array([c.q for c in commands])
    assert np.all(qs >= limits.lower - 1e-9) and np.all(qs <= limits.upper + 1e-9)
    assert all(c.gripper == (0.0, 0.0) for c in commands)
    final_left, _ = ik.tcp_positions(qs[-1])
    assert final_left[0] > start_left[0] + 0.05  # the arms followed the plan forward


def test_ik_service_survives_garbage_and_reports_it(cell):
    ik_service = cell.service("ik")
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,))
    with Node("probe", config) as node:
        wait_for_services(node.session, cell.cell, ["ik"])
        time.sleep(0.5)  # the token is declared just before the service subscribes
        for payload in (b"\x00garbage", b"\x81\xa1v\x02", b""):
            node.session.put(f"handover/{cell.cell}/plan/grip", payload)
        time.sleep(1.5)
        listing = cell.cli("list", "--json", "--wait", "1.2")
    assert ik_service.poll() is None
    import json

    counters = json.loads(listing.stdout)["services"]["ik"]
    assert counters["dropped_invalid"] == 3
    assert counters["published"] == 0
