"""Parts of a secured cell fail mid-handover: the robot's measured state says what happened.

Stale inputs (a publisher frozen with SIGSTOP, sockets still open) and services
killed with SIGKILL and started again, one cell per test, set up as compose sets
it up (each service with its own identity, the monitor as the observer).
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from services.cli.demo.cell import LocalCell
from services.cli.demo.faults import FaultyCell, between, commands_outside, dropped, first_after, held_still
from shared.bus import BusConfig, open_client_session
from shared.bus.watchdog import SafetyConfig
from shared.config import load_config, section
from shared.contract import Event, HandoverStart, RobotCommand, RobotState
from shared.monitoring.monitor import CellMonitor
from shared.robot import arm_joint_limits, bimanual_urdf
from shared.runtime import ControlConfig
from tests.conftest import run_cli, wait_for

pytestmark = [pytest.mark.integration, pytest.mark.slow]

PERIOD_S = section(load_config(), "control", ControlConfig).period_s
STALE_S = section(load_config(), "safety", SafetyConfig).input_stale_s


@pytest.fixture
def faulty(tmp_path):
    """A secured cell mid-handover, with its monitor; stopped at teardown."""
    secrets = tmp_path / "secrets"
    assert run_cli("secrets", "--out", str(secrets)).returncode == 0
    cell = FaultyCell(LocalCell(log_dir=tmp_path / "logs", secrets_dir=secrets), args={
        "sim": ["--objects", "book"], "mocap": ["--receiver-height", "1.75"],
        "recorder": ["--out", str(tmp_path / "cell.mcap")]})
    cell.cell.start_router()
    session = open_client_session(BusConfig(cell=cell.cell.cell, connect=(cell.cell.endpoint,),
                                            credentials=str(secrets / "observer.cred")))
    monitor = CellMonitor(session, cell.cell.cell)
    try:
        for name in ("recorder", "mocap", "hsmm", "grip", "ik"):
            cell.start(name)
        cell.cell.wait_until_alive(session, ["recorder", "mocap", "hsmm", "grip", "ik"])
        cell.start("sim")

        def mid_reach() -> bool:
            states = monitor.trace.of(RobotState)
            return (len(monitor.trace.of(RobotCommand)) > 20 and bool(states)
                    and all(states[-1].message.held_by_robot) and not any(states[-1].message.held_by_receiver))

        wait_for(mid_reach, 120, "the robot moving toward a reaching receiver")
        yield cell, monitor, session
    finally:
        monitor.close()
        session.close()
        cell.cell.stop()


def _limits():
    return arm_joint_limits(bimanual_urdf())


def _events(monitor: CellMonitor, kind: str, after_s: float) -> list[dict]:
    return [s.message.detail for s in monitor.trace.of(Event) if s.message.kind == kind and s.received_s > after_s]


def test_a_stale_input_holds_the_arms_and_motion_resumes_without_a_jump(faulty):
    cell, monitor, _ = faulty
    for stalled, silent_input, noticed_by in (("mocap", "mocap/receiver", "hsmm"), ("sim", "robot/state", "ik")):
        _stall_and_check(cell, monitor, stalled, silent_input, noticed_by)


def _stall_and_check(cell: FaultyCell, monitor: CellMonitor, stalled: str, silent_input: str,
                     noticed_by: str) -> None:
    limits = _limits()
    stopped_s, resumed_s = cell.stall(stalled, STALE_S + 1.5)
    wait_for(lambda: first_after(monitor.trace, RobotCommand, resumed_s) is not None, 30, "commands again")
    time.sleep(1.0)
    trace = monitor.trace

    stale = [e for e in _events(monitor, "input_stale", stopped_s) if e["input"] == silent_input]
    assert any(e["service"] == noticed_by for e in stale), stale
    assert all(e["silent_s"] > STALE_S for e in stale)
    resumed = [e for e in _events(monitor, "input_resumed", stopped_s) if e["input"] == silent_input]
    assert any(e["service"] == noticed_by and e["silent_s"] > STALE_S + 1.0 for e in resumed), resumed

    held = between(trace, RobotCommand, stopped_s + STALE_S + 0.1, resumed_s)
    assert held == [], f"{len(held)} commands while {silent_input} was silent"
    states_during = between(trace, RobotState, stopped_s + STALE_S + 0.1, resumed_s)
    assert held_still(states_during), "the arms held still"
    before = between(trace, RobotCommand, 0, resumed_s)[-1]  # the last one ik sent
    first_s = first_after(trace, RobotCommand, resumed_s)
    after = between(trace, RobotCommand, resumed_s, time.time())
    # a new handover between the two commands (by the senders' stamps: one may have begun just
    # before the stall, before ik had sent a command for it) restarts ik from the measured joints
    starts = [s.message.stamp for s in trace.of(HandoverStart)]
    if not any(before.stamp < t < after[0].stamp for t in starts):
        step = np.abs(np.array(after[0].q) - np.array(before.q)).max()
        assert step <= 1.5 * limits.velocity.max() * PERIOD_S, f"first command after the gap jumps {step:.3f} rad"
    else:  # a new handover began meanwhile: ik starts over from the measured joints
        measured_q = np.array(between(trace, RobotState, 0, first_s)[-1].q)
        assert np.abs(np.array(after[0].q) - measured_q).max() <= 0.15 + limits.velocity.max() * PERIOD_S
    # Within one scene: a reset for the next handover is a teleport, not a motion. Scenes are
    # told apart by the simulator's own stamps (it announces a start before the new scene's first
    # state): from the last start before the stall, if it came within the second before it
    # (CI saw a 0.87 rad "jump" from such a reset), to the first start after it. States of the
    # last 0.5 s are left out: their start may still be in flight.
    begin_s = max([stopped_s - 1.0, *(t for t in starts if t <= stopped_s)])
    end_s = min((t for t in starts if t > stopped_s), default=time.time() - 0.5)
    measured = [s.message.q for s in trace.of(RobotState) if begin_s <= s.message.stamp < end_s]
    assert np.abs(np.diff(np.array(measured), axis=0)).max() < 0.05, "the measured joints never jumped"
    states = [s.message for s in trace.of(RobotState)]
    assert not dropped(states) and all(all(s.held_by_robot) or any(s.held_by_receiver) for s in states[-50:])
    assert commands_outside(trace, limits.lower, limits.upper) == 0


def test_each_service_killed_and_restarted_mid_handover(faulty):
    cell, monitor, session = faulty
    limits = _limits()
    recovery_s = {}
    for name in ("mocap", "hsmm", "grip", "ik", "recorder", "sim"):
        killed_s = cell.kill(name)
        time.sleep(3.0)  # the servos first settle on the last command
        states = between(monitor.trace, RobotState, killed_s + 2.0, time.time())
        restarts = [s for s in monitor.trace.of(HandoverStart) if s.received_s > killed_s - 1.0]
        receiver_pulls = any(any(s.held_by_receiver or ()) for s in states)
        if name != "sim" and not restarts and not receiver_pulls:
            hands = np.array([s.hands.left + s.hands.right for s in states])
            # the arms get no new target (they keep the last one); what still moves them is the
            # simulated receiver's hands touching the object (the servos are stiff, not rigid),
            # and a receiver who holds it too pulls them along (no release without ik)
            assert between(monitor.trace, RobotCommand, killed_s + 0.2, time.time()) == []
            assert states and held_still(states, tol_m=0.03), \
                f"the arms moved {np.ptp(hands, axis=0).max():.4f} m while {name} was down"
        if name != "sim":
            assert not dropped(states), f"the object stayed held while {name} was down"
        cell.start(name)
        cell.cell.wait_until_alive(session, [name], timeout_s=60)
        alive_s = time.time()
        wait_for(lambda: first_after(monitor.trace, RobotCommand, alive_s) is not None, 30,
                 f"commands after {name} came back")
        recovery_s[name] = round(first_after(monitor.trace, RobotCommand, alive_s) - alive_s, 3)
    print(f"\nfirst command after each service's liveliness token came back [s]: {recovery_s}")
    assert commands_outside(monitor.trace, limits.lower, limits.upper) == 0
    kept = run_cli("info", str(cell.args["recorder"][1].replace(".mcap", ".1.mcap")), "--json")
    assert kept.returncode == 0 and '"truncated": true' in kept.stdout, "the killed recorder's file is kept"
    assert not dropped([s.message for s in monitor.trace.of(RobotState)][-25:])
