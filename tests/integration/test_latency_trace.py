"""Real grip and ik services stamp their receive and publish times into what they forward."""

from __future__ import annotations

import contextlib
import json
import threading
import time
from collections.abc import Iterator

import pytest

from shared.bus import BusConfig, Node
from shared.contract import HandsPlan, RobotCommand, RobotState
from services.cli.demo.cell import wait_for_services
from shared.kinematics import BimanualIK
from shared.robot import rest_posture
from tests.integration.test_robot_services import _state, _wait_for

pytestmark = pytest.mark.integration


@contextlib.contextmanager
def feeding_hand_plans(node: Node, services: list[str]) -> Iterator[None]:
    """Once ``services`` are up: a measured state and a hand plan at the rest posture every
    20 ms, on a thread, while the body runs (commands keep flowing while a tool listens)."""
    state = _state(rest_posture(), BimanualIK())
    plan = HandsPlan(left=state.hands.left, right=state.hands.right, phase=[1.0, 0.0, 0.0])
    publish_state, publish_plan = node.publisher(RobotState), node.publisher(HandsPlan)
    wait_for_services(node.session, node.config.cell, services)
    time.sleep(0.5)
    stop = threading.Event()

    def feed() -> None:
        while not stop.is_set():
            publish_state.put(state)
            publish_plan.put(plan)
            time.sleep(0.02)

    feeder = threading.Thread(target=feed)
    feeder.start()
    try:
        yield
    finally:
        stop.set()
        feeder.join()


def test_commands_carry_each_stage_in_order_and_list_shows_them(cell):
    cell.service("grip")
    cell.service("ik")
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,))
    commands: list[RobotCommand] = []
    with Node("probe", config) as node:
        node.subscribe(RobotCommand)
        with feeding_hand_plans(node, ["grip", "ik"]):
            for _ in range(10):
                commands.append(_wait_for(node, RobotCommand))
            listing = cell.cli("list", "--json", "--wait", "1.5")
    for command in commands:
        assert [row[0] for row in command.trace] == ["grip", "ik"]
        stamps = [command.origin] + [t for row in command.trace for t in row[1:]]
        assert stamps == sorted(stamps)  # frame <= grip in <= grip out <= ik in <= ik out
        assert command.trace[-1][2] == pytest.approx(command.stamp)
    assert listing.returncode == 0, listing.stderr
    stages = json.loads(listing.stdout)["stages"]
    assert list(stages) == ["grip", "ik"]
    assert stages["ik"]["count"] > 5 and stages["ik"]["stage_ms"]["p50"] >= 0.0
