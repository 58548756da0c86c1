"""The mocap service on a live bus with each of its sources."""

from __future__ import annotations

import json
import socket
import threading

import numpy as np
import pytest

from shared.config import load_config, section
from shared.data import SynthConfig, write_synthetic_dataset
from shared.runtime import ControlConfig
from tests.conftest import free_port
from tests.unit.test_mocap_natnet_client import FakeMotive, frame_packet

pytestmark = pytest.mark.integration


def _echo(cell, count: int) -> list[dict]:
    result = cell.cli("echo", f"handover/{cell.cell}/mocap/receiver", "--count", str(count), "--timeout", "40")
    assert result.returncode == 0, result.stderr
    return [json.loads(line)["payload"] for line in result.stdout.splitlines()]


def test_synthetic_receiver_streams_at_the_control_rate(cell):
    cell.service("mocap", "--receiver-height", "1.6")
    frames = _echo(cell, 40)
    stamps = np.array([f["stamp"] for f in frames])
    period_s = section(load_config(None), "control", ControlConfig).period_s  # 1/120 s by default
    assert np.median(np.diff(stamps)) == pytest.approx(period_s, rel=0.25)
    assert all(f["phase"] in ("idle", "reach", "transfer", "retreat") for f in frames)
    assert all(f["left"][1] < f["right"][1] for f in frames), "facing the robot, the left hand is at -y"


def test_replay_source_plays_a_take_in_the_dataset_layout(cell, tmp_path):
    report = write_synthetic_dataset(tmp_path, pairs=1, seed=5, config=SynthConfig(objects=("dishes",)))
    take = next(p for p in report.files if "double" in p.name)
    cell.service("mocap", "--demo", str(take))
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
