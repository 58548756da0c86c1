"""Recorder on a live bus: MCAP written byte for byte, summarised, replayed."""

from __future__ import annotations

import json
import signal
import time

import msgpack
import pytest

from shared.bus import BusConfig, Node
from services.cli.demo.cell import wait_for_services
from shared.contract import ReceiverHands, decode
from tests.conftest import run_cli
from shared.recording import LoggedSample, McapLog, read_samples, replay, summarize

pytestmark = pytest.mark.integration


def test_recorder_keeps_every_sample_including_invalid_ones(cell, tmp_path):
    out = tmp_path / "run.mcap"
    recorder = cell.service("recorder", "--out", str(out))
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,))
    with Node("probe", config) as node:
        wait_for_services(node.session, cell.cell, ["recorder"])
        time.sleep(0.5)  # the token is declared just before the service subscribes
        publisher = node.publisher(ReceiverHands)
        for i in range(20):
            publisher.put(ReceiverHands(left=[1, 0.2, 1 + i / 100], right=[1, -0.2, 1]))
            time.sleep(0.01)
        node.session.put(f"handover/{cell.cell}/mocap/receiver", b"\xc1 not msgpack")
        time.sleep(0.5)
    recorder.send_signal(signal.SIGTERM)
    recorder.wait(timeout=5)
    assert recorder.returncode == 0, recorder.stderr.read()

    samples = [s for s in read_samples(out) if s.key.endswith("mocap/receiver")]
    assert len(samples) == 21
    lefts = [decode(ReceiverHands, s.data).left[2] for s in samples[:20]]
    assert lefts == pytest.approx([1 + i / 100 for i in range(20)])
    assert samples[-1].data == b"\xc1 not msgpack"

    info = run_cli("info", str(out), "--json")
    summary = json.loads(info.stdout)
    channel = summary["channels"][f"handover/{cell.cell}/mocap/receiver"]
    assert channel == {"messages": 21, "invalid": 1, "rate_hz": pytest.approx(channel["rate_hz"])}


def test_replay_republishes_with_original_spacing_and_fresh_stamps(cell, tmp_path):
    out = tmp_path / "made.mcap"
    log = McapLog(out)
    base_ns = 1_700_000_000 * 10**9
    key = f"handover/{cell.cell}/mocap/receiver"
    for i in range(10):
        stamp = (base_ns + i * 50_000_000) / 1e9
        payload = msgpack.packb({"v": 1, "seq": i, "stamp": stamp, "origin": stamp,
                                 "left": [1.0, 0.2, 1.0], "right": [1.0, -0.2, 1.0]})
        log.write(LoggedSample(key, base_ns + i * 50_000_000 + 1_000_000, payload))
    log.close()
    assert summarize(out).messages == 10

    echo = cell.echo(key, "--count", "10", "--timeout", "30")
    replayed = cell.cli("replay", str(out), "--json")
    assert replayed.returncode == 0, replayed.stderr
    assert json.loads(replayed.stdout)["sent"] == 10
    out_lines, err = echo.communicate(timeout=40)
    messages = [json.loads(line)["payload"] for line in out_lines.splitlines()]
    assert [m["seq"] for m in messages] == list(range(10)), err
    gaps = [b["stamp"] - a["stamp"] for a, b in zip(messages, messages[1:])]
    assert all(0.03 < gap < 0.2 for gap in gaps), gaps
    assert abs(messages[-1]["stamp"] - time.time()) < 10.0


def test_replay_timing_follows_the_speed_factor():
    samples = [LoggedSample("handover/c/event/x", i * 10**9, b"raw") for i in range(4)]
    now = [100.0]
    sent: list[tuple[float, bytes]] = []

    def sleep(seconds: float) -> None:
        now[0] += seconds

    count = replay(samples, lambda k, d: sent.append((now[0], d)), speed=2.0,
                   clock=lambda: now[0], sleep=sleep)
    assert count == 4
    assert [t for t, _ in sent] == pytest.approx([100.0, 100.5, 101.0, 101.5])
    assert all(d == b"raw" for _, d in sent)
