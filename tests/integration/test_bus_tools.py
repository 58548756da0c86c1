"""echo, list and pub against a live router, and a foreign program on the bus."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import time

import pytest

from shared.bus import BusConfig, Node
from shared.contract import ReceiverHands

pytestmark = pytest.mark.integration

FOREIGN_PUBLISHER = textwrap.dedent(
    """
    # A program that knows only zenoh, msgpack and the README's key table.
    import sys, time, json, msgpack, zenoh
    endpoint, key, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(config) as session:
        publisher = session.declare_publisher(key)
        end = time.time() + seconds
        seq = 0
        while time.time() < end:
            now = time.time()
            publisher.put(msgpack.packb({"v": 1, "seq": seq, "stamp": now, "origin": now,
                                         "left": [0.9, 0.25, 1.1], "right": [0.9, -0.25, 1.1]}))
            seq += 1
            time.sleep(0.05)
    """
)


def test_echo_shows_what_a_foreign_program_publishes(cell):
    echo = cell.cli_background("echo", "handover/**", "--count", "2", "--timeout", "15")
    key = f"handover/{cell.cell}/mocap/receiver"
    foreign = subprocess.Popen([sys.executable, "-c", FOREIGN_PUBLISHER, cell.endpoint, key, "15"])
    try:
        out, err = echo.communicate(timeout=20)
    finally:
        foreign.kill()
        foreign.wait()
    assert echo.returncode == 0, err
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == 2
    assert lines[0]["key"] == key
    assert lines[0]["payload"]["left"] == [0.9, 0.25, 1.1]
    assert lines[1]["payload"]["seq"] > lines[0]["payload"]["seq"]


def test_echo_reports_undecodable_messages_on_stderr_and_goes_on(cell):
    echo = cell.echo(f"handover/{cell.cell}/**", "--count", "1", "--timeout", "30")
    bad = cell.cli("pub", f"handover/{cell.cell}/plan/hands", '{"left": [0,0,0]}')
    assert bad.returncode == 2
    good = cell.cli("pub", f"handover/{cell.cell}/mocap/receiver", '{"left": [1,0,1], "right": [1,0.3,1]}')
    assert good.returncode == 0 and "no subscriber" not in good.stderr, good.stderr
    out, err = echo.communicate(timeout=40)
    assert echo.returncode == 0, err
    assert json.loads(out)["payload"]["right"] == [1.0, 0.3, 1.0]


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        ('{"left": [0.5, 0.2, NaN], "right": [0.5, -0.2, 1.0]}', "field 'left[2]': must be finite"),
        ('{"left": [0.5, 0.2], "right": [0.5, -0.2, 1.0]}', "field 'left': expected 3 numbers, got 2"),
        ('{"left": [0.5, 0.2, 1.0]}', "missing required field 'right'"),
        ('{"v": 7, "left": [0.5, 0.2, 1.0], "right": [0.5, -0.2, 1.0]}', "unsupported schema version 7"),
        ("[1, 2]", "payload must be a JSON object"),
        ("{not json", "payload is not JSON"),
    ],
)
def test_pub_rejects_invalid_messages_with_a_clear_error(cell, payload, message):
    result = cell.cli("pub", f"handover/{cell.cell}/mocap/receiver", payload)
    assert result.returncode == 2
    assert message in result.stderr
    assert result.stdout == ""


def test_pub_rejects_keys_outside_the_contract(cell):
    result = cell.cli("pub", f"handover/{cell.cell}/robot/teleport", "{}")
    assert result.returncode == 2
    assert "known:" in result.stderr and "robot/command" in result.stderr


def test_list_shows_live_services_and_their_counters(cell):
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,), stats_period_s=0.3)
    with Node("probe", config) as node:
        publisher = node.publisher(ReceiverHands)
        for _ in range(5):
            publisher.put(ReceiverHands(left=[1, 0.2, 1], right=[1, -0.2, 1]))
        result = cell.cli("list", "--json", "--wait", "1.0")
    assert result.returncode == 0, result.stderr
    listing = json.loads(result.stdout)
    assert listing["cell"] == cell.cell
    assert listing["services"]["probe"]["published"] == 5
    assert listing["services"]["probe"]["dropped_invalid"] == 0


def test_pub_says_when_nobody_listens_and_sends_anyway(cell):
    key = f"handover/{cell.cell}/mocap/receiver"
    started = time.monotonic()
    lonely = cell.cli("pub", key, '{"left": [1,0,1], "right": [1,0.3,1]}', "--wait-subscribers", "0.5")
    assert lonely.returncode == 0, lonely.stderr
    assert f"handover pub: no subscriber of {key} after 0.5 s; sending anyway" in lonely.stderr
    assert time.monotonic() - started >= 0.5


def test_tools_fail_fast_with_a_clear_error_when_no_router_listens():
    from tests.conftest import REPO, free_port

    result = subprocess.run(
        [sys.executable, "-m", "services.cli", "echo", "handover/**", "--count", "1",
         "--connect", f"tcp/127.0.0.1:{free_port()}"],
        cwd=REPO, capture_output=True, text=True, timeout=30,
    )
    assert result.returncode == 2
    assert "cannot reach the Zenoh router" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_full_inbox_drops_old_samples_but_keeps_events(cell):
    from shared.contract import Event

    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,), inbox_depth=8)
    with Node("sink", config) as sink, Node("source", config) as source:
        sink.subscribe(ReceiverHands)
        sink.subscribe(Event, "handover_start")
        frames = source.publisher(ReceiverHands)
        events = source.publisher(Event, "handover_start")
        time.sleep(0.5)
        frames.put(ReceiverHands(left=[1, 0, 1], right=[1, 0.3, 1]))
        events.put(Event(kind="handover_start", detail={"index": 1}))
        for i in range(50):
            frames.put(ReceiverHands(left=[1, 0, 1 + i / 100], right=[1, 0.3, 1]))
        time.sleep(1.0)
        kept = []
        while (received := sink.receive(timeout_s=0.2)) is not None:
            kept.append(received.message)
        counters = sink.counters.snapshot()
    assert [m.kind for m in kept if isinstance(m, Event)] == ["handover_start"]
    assert len(kept) == 8
    # Zenoh orders samples per key, not across keys: the event may arrive after
    # the frames, so check the frames alone. The seven newest survive, in order.
    heights = [m.left[2] for m in kept if isinstance(m, ReceiverHands)]
    assert heights == pytest.approx([1 + i / 100 for i in range(43, 50)])
    assert counters["dropped_stale"] == 52 - 8


def test_a_late_tick_still_takes_in_what_was_queued(cell):
    """A fixed-rate loop whose tick ran past its deadline (``until_s`` already over) is
    still handed what queued up meanwhile, oldest first, and not more: otherwise a
    slow service's inbox fills and it acts on ever older inputs."""
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,))
    with Node("sink", config) as sink, Node("source", config) as source:
        sink.subscribe(ReceiverHands)
        frames = source.publisher(ReceiverHands)
        time.sleep(0.5)
        for i in range(5):
            frames.put(ReceiverHands(left=[1, 0, 1 + i / 100], right=[1, 0.3, 1]))
        time.sleep(0.5)  # the tick is late: all five are queued
        late = [m.left[2] for m in sink.messages(until_s=time.monotonic() - 0.01)]
        assert late == pytest.approx([1 + i / 100 for i in range(5)])
        assert list(sink.messages(until_s=time.monotonic() - 0.01)) == []  # nothing waited for
        frames.put(ReceiverHands(left=[1, 0, 2], right=[1, 0.3, 1]))
        on_time = [m.left[2] for m in sink.messages(until_s=time.monotonic() + 0.5)]
        assert on_time == pytest.approx([2.0])
