"""The mocap service on a live bus with each of its sources."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from services.cli.demo.cell import wait_for_services
from services.mocap.feed import observe_object
from services.mocap.sources import MocapConfig, build_source
from shared.bus import BusConfig, Node
from shared.config import load_config, section
from shared.contract import HandPair, ObjectPose, ReceiverHands, RobotState
from shared.mocap.clock import RobotClock
from shared.data import SynthConfig, write_synthetic_dataset
from shared.runtime import ControlConfig
from tests.conftest import REPO, free_port, run_cli
from tests.unit.test_mocap_natnet_client import FakeMotive, frame_packet

pytestmark = pytest.mark.integration


def _echo(cell, count: int) -> list[dict]:
    result = cell.cli("echo", f"handover/{cell.cell}/mocap/receiver", "--count", str(count), "--timeout", "40")
    assert result.returncode == 0, result.stderr
    return [json.loads(line)["payload"] for line in result.stdout.splitlines()]


def test_synthetic_receiver_streams_at_the_control_rate(cell):
    cell.service("mocap", "--receiver-height", "1.6", "--clock", "wall")
    frames = _echo(cell, 40)
    stamps = np.array([f["stamp"] for f in frames])
    period_s = section(load_config(None), "control", ControlConfig).period_s  # 1/120 s by default
    assert np.median(np.diff(stamps)) == pytest.approx(period_s, rel=0.25)
    assert all(f["phase"] in ("idle", "reach", "transfer", "retreat") for f in frames)
    assert all(f["left"][1] < f["right"][1] for f in frames), "facing the robot, the left hand is at -y"


def _frames_until(node: Node, deadline_s: float, count: int | None = None) -> list[ReceiverHands]:
    """The frames received until ``deadline_s`` (a monotonic time), or until ``count`` came."""
    frames: list[ReceiverHands] = []
    while (count is None or len(frames) < count) and (remaining_s := deadline_s - time.monotonic()) > 0:
        received = node.receive(timeout_s=remaining_s)
        if received is not None and isinstance(received.message, ReceiverHands):
            frames.append(received.message)
    return frames


def test_on_the_simulators_clock_each_state_is_one_frame_at_its_simulated_time(cell):
    """A simulator at half real time: states 1/120 s of simulated time apart, sent every
    1/60 s. The person moves by the simulated time, one frame per state: the frames are
    what the same receiver computes offline at those times, bit for bit."""
    period_s = section(load_config(None), "control", ControlConfig).period_s
    cell.service("mocap", "--receiver-height", "1.6")  # the default clock: sim
    states = [RobotState(q=[0.0] * 14, hands=HandPair(left=[0.45, 0.2, 1.1], right=[0.45, -0.2, 1.1]),
                         gripper=[0.0, 0.0], object=ObjectPose(position=[0.45, 0.0, 1.1], quat_wxyz=[1, 0, 0, 0]),
                         held_by_robot=[True, True], held_by_receiver=[False, False], sim_time_s=k * period_s)
              for k in range(1, 181)]
    frames: list[ReceiverHands] = []
    with Node("probe", BusConfig(cell=cell.cell, connect=(cell.endpoint,))) as node:
        node.subscribe(ReceiverHands)
        publish_state = node.publisher(RobotState)
        wait_for_services(node.session, cell.cell, ["mocap"])
        time.sleep(0.5)  # the token is declared just before the service subscribes
        assert node.receive(timeout_s=0.3) is None, "no frame before the first state"
        for state in states:
            publish_state.put(state)
            frames += _frames_until(node, time.monotonic() + 2 * period_s)  # drained, the inbox is bounded
        frames += _frames_until(node, time.monotonic() + 10.0, len(states) - len(frames))
    assert len(frames) == len(states)
    source, clock = build_source(MocapConfig(receiver_height_m=1.6)), RobotClock()
    offline = [source.next_frame(clock.time_of(state), scene=observe_object(state, None)) for state in states]
    assert [f.left for f in frames] == [tuple(o.left.tolist()) for o in offline]
    assert [f.right for f in frames] == [tuple(o.right.tolist()) for o in offline]
    assert np.ptp([f.left[0] for f in frames]) > 0.05, "the receiver reaches within 1.5 s of simulated time"


def test_replay_source_plays_a_take_in_the_dataset_layout(cell, tmp_path):
    report = write_synthetic_dataset(tmp_path, pairs=1, seed=5, config=SynthConfig(objects=("dishes",)))
    take = next(p for p in report.files if "double" in p.name)
    cell.service("mocap", "--demo", str(take), "--clock", "wall")
    frames = _echo(cell, 240)  # 2 s of a take
    lefts = np.array([f["left"] for f in frames])
    assert np.ptp(lefts[:, 0]) > 0.005, "the receiver moves"
    assert {f["phase"] for f in frames} <= {"reach", "transfer", "retreat", None}
    assert all(f["object"] is not None for f in frames)


def test_natnet_source_publishes_what_a_motive_server_streams(cell):
    motive = FakeMotive()
    data_port = free_port()
    stop = threading.Event()

    def stream() -> None:
        sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        number = 0
        while not stop.wait(1 / 120):
            number += 1
            sender.sendto(frame_packet(number), ("127.0.0.1", data_port))
        sender.close()

    streamer = threading.Thread(target=stream, daemon=True)
    streamer.start()
    try:
        cell.service(
            "mocap", "--natnet-server", "127.0.0.1",
            "--set", f"mocap.natnet.command_port={motive.port}",
            "--set", f"mocap.natnet.data_port={data_port}",
            "--set", "mocap.natnet.local_address=127.0.0.1",
            "--set", "mocap.natnet.multicast=false",
        )
        frames = _echo(cell, 10)
        listing = cell.cli("list", "--json", "--wait", "1.2")
    finally:
        stop.set()
        streamer.join(timeout=2)
        motive.close()
    # Motive y-up (0.6, 1.1, 0.2) becomes the robot frame's (0.6, -0.2, 1.1)
    np.testing.assert_allclose(frames[-1]["left"], [0.6, -0.2, 1.1], atol=1e-5)
    np.testing.assert_allclose(frames[-1]["right"], [0.6, 0.2, 1.1], atol=1e-5)
    counters = json.loads(listing.stdout)["services"]["mocap"]
    assert counters["natnet_frames"] >= 10 and counters["natnet_malformed"] == 0


def test_a_simulator_hosting_mocap_steps_the_person_right_after_each_state(cell):
    """``sim --with-mocap``: one ``mocap/receiver`` frame per ``robot/state``, published just
    after it in the same tick; mocap listed and counted as a service of its own; and the
    person's hands move in the simulated world with no mocap process (they take the object)."""
    states: dict[int, RobotState] = {}
    frames: dict[int, ReceiverHands] = {}
    with Node("probe", BusConfig(cell=cell.cell, connect=(cell.endpoint,))) as node:
        node.subscribe(RobotState)
        node.subscribe(ReceiverHands)
        sim = cell.service("sim", "--with-mocap", "--objects", "book", "--set", "mocap.receiver_height_m=1.7")
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and not any(any(s.held_by_receiver or ()) for s in states.values()):
            received = node.receive(timeout_s=0.5)
            if received is not None:
                message = received.message
                (states if isinstance(message, RobotState) else frames)[message.seq] = message
        services = _listed(cell, {"sim", "mocap"})
    assert sim.poll() is None, sim.stderr.read() if sim.stderr else ""
    assert any(any(s.held_by_receiver or ()) for s in states.values()), "the receiver took the object within 60 s"
    paired = sorted(set(states) & set(frames))
    assert len(paired) > 100 and len(paired) >= len(states) - 2, (len(paired), len(states), len(frames))
    for seq in paired:  # frame k is computed from state k, before state k + 1 is sent
        assert states[seq].stamp <= frames[seq].stamp
        if seq + 1 in states:
            assert frames[seq].stamp <= states[seq + 1].stamp
    assert {f.phase for f in frames.values()} >= {"idle", "reach"}
    assert {"sim", "mocap"} <= set(services), services
    assert services["mocap"]["published"] > 100 and services["mocap"]["received"] >= services["mocap"]["published"]


def _listed(cell, names: set[str], timeout_s: float = 20.0) -> dict[str, dict]:
    """``handover list``'s services once all of ``names`` are among them (or at the deadline:
    what it listed last), on a loaded machine a listing can miss a stats message."""
    deadline = time.monotonic() + timeout_s
    while True:
        listing = cell.cli("list", "--json", "--wait", "1.5")
        assert listing.returncode == 0, listing.stderr
        services = json.loads(listing.stdout)["services"]
        if names <= set(services) or time.monotonic() > deadline:
            return services


def test_a_simulator_refuses_to_host_a_wall_clock_source():
    result = subprocess.run([sys.executable, "-m", "services.sim", "--with-mocap", "--set", "mocap.clock=wall"],
                            cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode != 0
    assert "--with-mocap" in result.stderr and "start the mocap service" in result.stderr, result.stderr[-2000:]


@pytest.mark.slow
def test_a_demo_with_the_person_in_the_simulator_hands_over(tmp_path):
    result = run_cli("demo", "--chain", "--mocap-in-sim", "--handovers", "1", "--objects", "book",
                     "--receiver-height", "1.7", "--out", str(tmp_path), "--json", timeout_s=400)
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads(result.stdout)
    assert summary["succeeded"] == 1 and summary["dropped"] == 0, summary["per_handover"]
    assert "mocap" not in summary["exit_codes"] and summary["exit_codes"].get("sim") == 0, summary["exit_codes"]
