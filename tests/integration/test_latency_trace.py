"""Real grip and ik services stamp their receive and publish times into what they forward."""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest

from shared.bus import BusConfig, Node
from shared.contract import HandsPlan, RobotCommand, RobotState
from services.cli.demo.cell import wait_for_services
from shared.kinematics import BimanualIK
from shared.robot import rest_posture
from tests.integration.test_robot_services import _state, _wait_for

pytestmark = pytest.mark.integration


def test_commands_carry_each_stage_in_order_and_list_shows_them(cell):
    cell.service("grip")
    cell.service("ik")
    ik = BimanualIK()
    state = _state(rest_posture(), ik)
    left, right = np.array(state.hands.left), np.array(state.hands.right)
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,))
    commands: list[RobotCommand] = []
    with Node("probe", config) as node:
        node.subscribe(RobotCommand)
        publish_state, publish_plan = node.publisher(RobotState), node.publisher(HandsPlan)
        wait_for_services(node.session, cell.cell, ["grip", "ik"])
        time.sleep(0.5)
        stop = threading.Event()

        def feed() -> None:  # keep commands flowing while `handover list` listens
            while not stop.is_set():
                publish_state.put(state)
                publish_plan.put(HandsPlan(left=left.tolist(), right=right.tolist(), phase=[1.0, 0.0, 0.0]))
                time.sleep(0.02)

        feeder = threading.Thread(target=feed)
        feeder.start()
        try:
            for _ in range(10):
                commands.append(_wait_for(node, RobotCommand))
            listing = cell.cli("list", "--json", "--wait", "1.5")
        finally:
            stop.set()
            feeder.join()
    for command in commands:
        assert [row[0] for row in command.trace] == ["grip", "ik"]
        stamps = [command.origin] + [t for row in command.trace for t in row[1:]]
        assert stamps == sorted(stamps)  # frame <= grip in <= grip out <= ik in <= ik out
        assert command.trace[-1][2] == pytest.approx(command.stamp)
    assert listing.returncode == 0, listing.stderr
    stages = json.loads(listing.stdout)["stages"]
    assert list(stages) == ["grip", "ik"]
    assert stages["ik"]["count"] > 5 and stages["ik"]["stage_ms"]["p50"] >= 0.0
