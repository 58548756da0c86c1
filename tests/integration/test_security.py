"""The secured bus on loopback, set up as compose sets it up: who may move the robot.

One cell, secured with credentials from ``handover secrets``: first the simulator
alone (nothing commands the arms, so any motion would be an intruder's), attacked
by an anonymous session, a wrong password and authenticated identities publishing
on every key they may not; then the rest of the pipeline with its own identities.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import zenoh

from shared.bus import BusConfig, open_client_session
from shared.bus.credentials import Credentials, read_credentials
from shared.contract import (
    Event,
    HandoverStart,
    GripPlan,
    HandPair,
    HandsPlan,
    ObjectPose,
    ReceiverHands,
    RobotCommand,
    RobotState,
    ServiceStats,
    encode,
    topic_key,
)
from services.cli.demo.cell import LocalCell
from shared.monitoring.monitor import CellMonitor
from tests.conftest import REPO, run_cli, wait_for

pytestmark = [pytest.mark.integration, pytest.mark.slow]

MARK = 424242  # the intruders' seq: no message of the cell carries it this early


def _intruder_messages(cell: str, target_q: list[float]) -> dict[str, bytes]:
    """A valid message on every key of the contract, marked by ``seq``."""
    now = time.time()
    hands = HandPair(left=[0.5, 0.25, 1.0], right=[0.5, -0.25, 1.0])
    messages = {
        topic_key(cell, ReceiverHands): ReceiverHands(left=[0.6, 0.2, 1.0], right=[0.6, -0.2, 1.0]),
        topic_key(cell, RobotState): RobotState(q=target_q, hands=hands, gripper=[0.0, 0.0],
                                                object=ObjectPose(position=[0.5, 0, 1], quat_wxyz=[1, 0, 0, 0])),
        topic_key(cell, HandsPlan): HandsPlan(left=[0.6, 0.2, 1.0], right=[0.6, -0.2, 1.0], phase=[1, 0, 0]),
        topic_key(cell, GripPlan): GripPlan(left=[0.6, 0.2, 1.0], right=[0.6, -0.2, 1.0], grip=[0, 0.4, 0],
                                            status="qp"),
        topic_key(cell, RobotCommand): RobotCommand(q=target_q, gripper=[0.08, 0.08]),
        topic_key(cell, HandoverStart): Event(kind="handover_start", detail={"index": 99}),
        topic_key(cell, Event, "input_stale"): Event(kind="input_stale", detail={"input": "robot/state"}),
        topic_key(cell, ServiceStats, "ik"): ServiceStats(service="ik", counters={"published": 1}),
    }
    return {key: encode(type(m)(**{**m.__dict__, "seq": MARK, "stamp": now, "origin": now}))
            for key, m in messages.items()}


def _session(endpoint: str, credentials: Credentials | None) -> zenoh.Session:
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    if credentials is not None:
        credentials.apply(config)
    return zenoh.open(config)


def test_only_the_cells_identities_publish_and_the_robot_obeys_no_one_else(tmp_path):
    secrets = tmp_path / "secrets"
    made = run_cli("secrets", "--out", str(secrets), "--json")
    assert made.returncode == 0, made.stderr
    assert {"ik", "sim", "mocap", "hsmm", "grip", "recorder", "observer"} <= set(json.loads(made.stdout)["created"])
    cell = LocalCell(log_dir=tmp_path / "logs", secrets_dir=secrets)
    cell.start_router()
    observer = open_client_session(BusConfig(cell=cell.cell, connect=(cell.endpoint,),
                                             credentials=str(secrets / "observer.cred")))
    monitor = CellMonitor(observer, cell.cell)
    seen_marked: list[str] = []
    raw = observer.declare_subscriber(
        f"handover/{cell.cell}/**",
        lambda s: seen_marked.append(str(s.key_expr)) if _marked(s.payload.to_bytes()) else None)
    try:
        cell.start("sim", "--objects", "book")
        cell.wait_until_alive(observer, ["sim"])
        wait_for(lambda: len(monitor.trace.of(RobotState)) > 20, 30, "robot states")
        q_before = np.array(monitor.trace.of(RobotState)[-1].message.q)
        target = (q_before + 0.5).tolist()
        messages = _intruder_messages(cell.cell, target)

        # No login, or a wrong password: the router refuses the session itself.
        for credentials in (None, Credentials("ik", "not-the-password"), Credentials("intruder", "x")):
            with pytest.raises(zenoh.ZError):
                _session(cell.endpoint, credentials).close()
        refused = run_cli("pub", topic_key(cell.cell, RobotCommand), json.dumps({"q": target, "gripper": [0, 0]}),
                          "--connect", cell.endpoint, "--cell", cell.cell)
        assert refused.returncode != 0, refused.stdout

        # Logged in as someone else: every key this identity may not publish on.
        allowed = {"observer": set(), "mocap": {"mocap/receiver", "event/input_stale"},
                   "recorder": set(), "grip": {"plan/grip", "event/input_stale"}}
        sent = 0
        for user, own in allowed.items():
            session = _session(cell.endpoint, read_credentials(secrets / f"{user}.cred"))
            try:
                for key, payload in messages.items():
                    if key.split("/", 2)[2] not in own:
                        for _ in range(20):
                            session.put(key, payload)
                            sent += 1
                time.sleep(0.3)
            finally:
                session.close()
        time.sleep(1.0)
        states_after = [s.message for s in monitor.trace.of(RobotState)][-25:]

        # The cell's own identities: the pipeline runs and the observer sees it.
        for name in ("mocap", "hsmm", "grip", "ik"):
            cell.start(name)
        wait_for(lambda: len(monitor.trace.of(RobotCommand)) > 30, 90, "commands from ik")
        # stats come once a second: wait for every identity's, not a number of 120 Hz commands
        wait_for(lambda: {"sim", "ik", "grip", "hsmm", "mocap"} <= set(monitor.trace.stats), 30, "every identity's stats")
        # The observer's own identity, from a session of its own (a session delivers its own
        # puts to its own subscribers without the router), declares a publisher: still nothing.
        second = _session(cell.endpoint, read_credentials(secrets / "observer.cred"))
        publisher = second.declare_publisher(topic_key(cell.cell, RobotCommand))
        for _ in range(20):
            publisher.put(messages[topic_key(cell.cell, RobotCommand)])
        time.sleep(0.5)
        second.close()
    finally:
        raw.undeclare()
        monitor.close()
        observer.close()
        codes = cell.stop()
    assert sent > 100
    assert seen_marked == [], f"intruders' messages reached a subscriber on {sorted(set(seen_marked))}"
    moved = max(np.abs(np.array(s.q) - q_before).max() for s in states_after)
    assert moved < 0.01, f"the arms moved {moved:.3f} rad while only intruders spoke"
    assert all(m.message.seq != MARK for m in monitor.trace.of(RobotCommand))
    assert len(monitor.trace.of(ReceiverHands)) > 30 and len(monitor.trace.of(HandsPlan)) > 30
    assert {"sim", "ik", "grip", "hsmm", "mocap"} <= set(monitor.trace.stats), "stats of every identity"
    assert all(code == 0 for code in codes.values()), codes


def test_the_observer_identity_lists_echoes_and_records(tmp_path):
    secrets = tmp_path / "secrets"
    assert run_cli("secrets", "--out", str(secrets)).returncode == 0
    cell = LocalCell(log_dir=tmp_path / "logs", secrets_dir=secrets)
    cell.start_router()
    try:
        cell.start("sim", "--objects", "book")
        flags = ("--connect", cell.endpoint, "--cell", cell.cell, "--credentials", str(secrets / "observer.cred"))
        listing = None
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            listing = run_cli("list", "--json", *flags)
            if listing.returncode == 0 and "sim" in json.loads(listing.stdout)["services"]:
                break
            time.sleep(0.5)
        echo = run_cli("echo", f"handover/{cell.cell}/robot/state", "--count", "3", "--timeout", "20", *flags)
        record = subprocess.Popen([sys.executable, "-m", "services.cli", "record", "--out", str(tmp_path / "o.mcap"),
                                   *flags], cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        time.sleep(4.0)
        record.send_signal(signal.SIGTERM)
        record.wait(timeout=15)
        anonymous = run_cli("echo", f"handover/{cell.cell}/robot/state", "--count", "1", "--timeout", "5",
                            "--connect", cell.endpoint, "--cell", cell.cell)
    finally:
        cell.stop()
    assert listing is not None and "sim" in json.loads(listing.stdout)["services"], listing.stderr
    assert echo.returncode == 0 and len(echo.stdout.splitlines()) == 3, echo.stderr
    assert anonymous.returncode != 0 and "cannot reach" in anonymous.stderr
    info = json.loads(run_cli("info", str(tmp_path / "o.mcap"), "--json").stdout)
    assert info["channels"][f"handover/{cell.cell}/robot/state"]["messages"] > 20


def _marked(data: bytes) -> bool:
    import msgpack

    try:
        message = msgpack.unpackb(data)
    except Exception:
        return False
    return isinstance(message, dict) and message.get("seq") == MARK


@pytest.mark.parametrize("mocap_in_sim", [False, True], ids=["mocap-own-process", "mocap-in-sim"])
def test_the_chain_identity_runs_the_planner_grip_and_ik_on_a_secured_bus(tmp_path, mocap_in_sim):
    """... and the simulator's identity may host the synthetic person (``sim --with-mocap``)."""
    secrets = tmp_path / "secrets"
    assert run_cli("secrets", "--out", str(secrets)).returncode == 0
    cell = LocalCell(log_dir=tmp_path / "logs", secrets_dir=secrets)
    cell.start_router()
    observer = open_client_session(BusConfig(cell=cell.cell, connect=(cell.endpoint,),
                                             credentials=str(secrets / "observer.cred")))
    monitor = CellMonitor(observer, cell.cell)
    try:
        if not mocap_in_sim:
            cell.start("mocap")
        cell.start("chain")  # as the chain identity, with what the planner, grip and ik may publish
        cell.wait_until_alive(observer, ([] if mocap_in_sim else ["mocap"]) + ["chain", "hsmm", "grip", "ik"])
        cell.start("sim", "--objects", "book", *(["--with-mocap"] if mocap_in_sim else []))
        wait_for(lambda: len(monitor.trace.of(RobotCommand)) > 30, 90, "commands from the chain's ik")
        wait_for(lambda: {"chain", "hsmm", "grip", "ik", "mocap"} <= set(monitor.trace.stats), 30, "each stage's stats")
    finally:
        monitor.close()
        observer.close()
        codes = cell.stop()
    assert len(monitor.trace.of(HandsPlan)) > 30 and len(monitor.trace.of(GripPlan)) > 30
    assert all(code == 0 for code in codes.values()), codes
