"""A dead or silent neighbour: the cell holds still and safe, nothing drops."""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest

from shared.bus import BusConfig, open_client_session
from shared.contract import ReceiverHands, RobotCommand, RobotState
from services.cli.demo.cell import LocalCell
from shared.monitoring.monitor import CellMonitor
from shared.robot import arm_joint_limits, bimanual_urdf
from tests.conftest import wait_for

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def test_robot_holds_the_object_still_when_mocap_dies(tmp_path):
    cell = LocalCell(log_dir=tmp_path)
    cell.start_router()
    session = open_client_session(BusConfig(cell=cell.cell, connect=(cell.endpoint,)))
    monitor = CellMonitor(session, cell.cell)
    try:
        for name, args in (("sim", ["--objects", "dishes"]), ("mocap", ["--receiver-height", "1.75"]),
                           ("hsmm", []), ("grip", []), ("ik", [])):
            cell.start(name, *args)
        def mid_reach() -> bool:
            frames, states = monitor.trace.of(ReceiverHands), monitor.trace.of(RobotState)
            return (len(monitor.trace.of(RobotCommand)) > 20 and frames and states
                    and frames[-1].message.phase == "reach" and all(states[-1].message.held_by_robot)
                    and not any(states[-1].message.held_by_receiver))

        wait_for(mid_reach, 90, "the robot moving toward a reaching receiver")
        cell.processes["mocap"].send_signal(signal.SIGKILL)
        killed_s = time.time()
        time.sleep(4.0)
        states = [s.message for s in monitor.trace.of(RobotState) if s.received_s > killed_s + 1.0]
        commands = [s.message for s in monitor.trace.of(RobotCommand) if s.received_s > killed_s + 0.5]
    finally:
        monitor.close()
        session.close()
        codes = cell.stop()
    assert len(states) > 50, "the simulator kept publishing"
    assert not commands, "no new commands without mocap frames"
    assert not any(s.dropped for s in states)
    assert all(all(s.held_by_robot) for s in states), "the robot kept its grip"
    hands = np.array([s.hands.left for s in states])
    assert np.ptp(hands, axis=0).max() < 0.005, "the arms held still"
    limits = arm_joint_limits(bimanual_urdf())
    q = np.array([s.q for s in states])
    assert np.all(q >= limits.lower - 0.01) and np.all(q <= limits.upper + 0.01)
    assert all(code == 0 for name, code in codes.items() if name != "mocap"), codes
