"""The recorder keeps what it acknowledged: through ``kill -9``, and at 1 kHz per key."""

from __future__ import annotations

import json
import signal
import threading
import time

import pytest

from shared.bus import BusConfig, Node
from shared.contract import ReceiverHands, RobotCommand, decode, topic_key
from shared.recording import read_samples
from shared.recording.mcap_log import read_recording
from shared.runtime import Ticker
from tests.conftest import run_cli, wait_for

pytestmark = [pytest.mark.integration, pytest.mark.slow]

ZEROS = [0.0] * 14


def _alive(node: Node, service: str) -> bool:
    replies = node.session.liveliness().get(f"handover/{node.config.cell}/alive/{service}", timeout=1.0)
    return any(reply.ok is not None for reply in replies)


def _publish(node: Node, count: int, rate_hz: float, stop: threading.Event | None = None) -> dict[str, int]:
    """``count`` messages on each of two keys at ``rate_hz``; what each publisher sent."""
    hands, command = node.publisher(ReceiverHands), node.publisher(RobotCommand)
    sent = {}
    ticker = Ticker(1.0 / rate_hz)
    for _ in range(count):
        if stop is not None and stop.is_set():
            break
        sent[hands] = hands.put(ReceiverHands(left=[0.6, 0.2, 1.0], right=[0.6, -0.2, 1.0])).seq + 1
        sent[command] = command.put(RobotCommand(q=ZEROS, gripper=[0.0, 0.0])).seq + 1
        ticker.advance()
        time.sleep(max(0.0, ticker.next_s - time.monotonic()))
    return {node.key(ReceiverHands): sent.get(hands, 0), node.key(RobotCommand): sent.get(command, 0)}


def test_kill_9_leaves_a_readable_file_with_everything_older_than_a_second(cell, tmp_path):
    out = tmp_path / "killed.mcap"
    recorder = cell.service("recorder", "--out", str(out))
    with Node("publisher", BusConfig(cell=cell.cell, connect=(cell.endpoint,))) as node:
        wait_for(lambda: _alive(node, "recorder"), 60, "the recorder")
        stop = threading.Event()
        publishing = threading.Thread(target=_publish, args=(node, 100_000, 200.0, stop))
        publishing.start()
        time.sleep(3.0)
        recorder.send_signal(signal.SIGKILL)
        killed_s = time.time()
        recorder.wait(timeout=10)
        time.sleep(0.3)
        stop.set()
        publishing.join()

    info = run_cli("info", str(out), "--json")
    assert info.returncode == 0, info.stderr
    summary = json.loads(info.stdout)
    assert summary["truncated"] is True
    key = topic_key(cell.cell, ReceiverHands)
    stamps = {m.seq: m.stamp for m in (decode(ReceiverHands, s.data) for s in read_samples(out, key))}
    old_enough = [seq for seq, stamp in stamps.items() if stamp < killed_s - 1.0]
    assert len(old_enough) > 300, "the recorder ran for seconds at 200 Hz"
    assert sorted(old_enough) == list(range(len(old_enough))), "every message older than 1 s is in the file"
    assert summary["channels"][key]["messages"] == len(stamps)


def test_at_1_khz_per_key_the_recorder_loses_nothing(cell, tmp_path):
    out = tmp_path / "fast.mcap"
    recorder = cell.service("recorder", "--out", str(out))
    with Node("publisher", BusConfig(cell=cell.cell, connect=(cell.endpoint,))) as node:
        wait_for(lambda: _alive(node, "recorder"), 60, "the recorder")
        started = time.monotonic()
        sent = _publish(node, 3000, 1000.0)
        elapsed_s = time.monotonic() - started
        published = node.counters.snapshot()["published"]
        time.sleep(1.0)
    recorder.send_signal(signal.SIGTERM)
    assert recorder.wait(timeout=15) == 0
    samples, truncated = read_recording(out)
    recorded = {key: sum(1 for s in samples if s.key == key) for key in sent}
    print(f"\n1 kHz recording: {published} messages on 2 keys in {elapsed_s:.2f} s "
          f"({published / elapsed_s / 2:.0f} Hz per key), recorded {recorded}")
    assert not truncated
    assert published == sum(sent.values()) == 6000
    assert recorded == sent, "the recorder lost messages"
