"""Tools for people and external programs: ``echo``, ``list``, ``pub``.

They are lenient observers: ``echo`` shows what it cannot decode on stderr and
goes on. ``pub`` is strict: it refuses a message the contract rejects.
"""

from __future__ import annotations

import argparse
import json
import queue
import sys
import time
from typing import TYPE_CHECKING, Any

from shared.config import add_config_args, config_from_args
from shared.contract import (
    ServiceStats,
    decode,
    decode_for_key,
    encode,
    message_type_for_key,
)
from shared.contract.keys import ALIVE, ROOT
from shared.contract.trace import stage_latencies
from services.cli.latency import TracedCommands, print_stage_table
from shared.errors import ContractError

if TYPE_CHECKING:
    from shared.bus import KeyPublishers


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    echo = subparsers.add_parser("echo", help="print decoded messages as JSON lines")
    echo.add_argument("keyexpr", help="Zenoh key expression, e.g. 'handover/**'")
    echo.add_argument("--count", type=int, default=None, help="stop after N messages")
    echo.add_argument("--timeout", type=float, default=None, help="stop after S seconds")
    add_config_args(echo)
    echo.set_defaults(handler=echo_command)

    listing = subparsers.add_parser("list", help="live services and their counters")
    listing.add_argument("--wait", type=float, default=1.5, help="seconds to collect counters")
    listing.add_argument("--json", action="store_true", help="one JSON object on stdout")
    add_config_args(listing)
    listing.set_defaults(handler=list_command)

    pub = subparsers.add_parser("pub", help="publish one message validated against the contract")
    pub.add_argument("key", help="full key, e.g. handover/cell0/mocap/receiver")
    pub.add_argument("payload", help="JSON map; v, seq, stamp and origin are filled when absent")
    pub.add_argument("--json", action="store_true", help="print the sent message as JSON")
    add_subscriber_wait(pub)
    add_config_args(pub)
    pub.set_defaults(handler=pub_command)


def add_subscriber_wait(parser: argparse.ArgumentParser) -> None:
    """``--wait-subscribers S``, for the tools that publish."""
    parser.add_argument("--wait-subscribers", type=float, default=3.0, metavar="S",
                        help="wait up to S s for a subscriber before sending (default 3; 0: send at once)")


def wait_for_listeners(publishers: KeyPublishers, wait_s: float, tool: str) -> None:
    """Wait for a subscriber of any of ``publishers``; if none comes
    within ``wait_s``, say so on stderr, since a wrong key or cell is the likely cause, and
    let the caller send anyway."""
    if not publishers.await_subscribers(wait_s):
        keys = publishers.keys
        named = ", ".join(keys[:3]) + (f" and {len(keys) - 3} more" if len(keys) > 3 else "")
        print(f"handover {tool}: no subscriber of {named} after {wait_s:g} s; sending anyway", file=sys.stderr)


def _open(args: argparse.Namespace):
    from shared.bus import BusConfig, open_client_session

    tree = config_from_args(args)
    bus = BusConfig.from_tree(tree)
    return bus, open_client_session(bus)


def echo_command(args: argparse.Namespace) -> int:
    _, session = _open(args)
    samples: queue.Queue = queue.Queue()
    subscriber = session.declare_subscriber(
        args.keyexpr, lambda s: samples.put((str(s.key_expr), s.payload.to_bytes()))
    )
    # A script that starts echo and then publishes waits for this line, not for a guessed
    # delay: on a loaded machine opening the session takes seconds.
    print(f"handover echo: listening on {args.keyexpr}", file=sys.stderr, flush=True)
    deadline = None if args.timeout is None else time.monotonic() + args.timeout
    printed = 0
    try:
        while args.count is None or printed < args.count:
            wait = 0.2 if deadline is None else min(0.2, deadline - time.monotonic())
            if wait <= 0:
                break
            try:
                key, data = samples.get(timeout=wait)
            except queue.Empty:
                continue
            if key.split("/")[2:3] == [ALIVE]:
                continue
            try:
                message = decode_for_key(key, data)
            except ContractError as error:
                print(f"handover echo: {key}: {error}", file=sys.stderr)
                continue
            print(json.dumps({"key": key, "payload": message.to_wire()}), flush=True)
            printed += 1
    except KeyboardInterrupt:
        pass
    finally:
        subscriber.undeclare()
        session.close()
    if args.count is not None and printed < args.count:
        print(f"handover echo: timeout after {printed} of {args.count} messages", file=sys.stderr)
        return 1
    return 0


def list_command(args: argparse.Namespace) -> int:
    bus, session = _open(args)
    stats: dict[str, dict[str, int]] = {}
    subscriber = session.declare_subscriber(
        f"{ROOT}/{bus.cell}/stats/*", lambda s: _collect_stats(stats, s.payload.to_bytes())
    )
    commands = TracedCommands(session, bus.cell)
    try:
        time.sleep(args.wait)  # stats arrive once a second
        alive = sorted(
            str(reply.ok.key_expr).rsplit("/", 1)[-1]
            for reply in session.liveliness().get(f"{ROOT}/{bus.cell}/{ALIVE}/*", timeout=1.0)
            if reply.ok is not None
        )
    finally:
        commands.close()
        subscriber.undeclare()
        session.close()
    services = {name: stats.get(name, {}) for name in alive}
    stages = stage_latencies(commands.messages)
    if args.json:
        print(json.dumps({"cell": bus.cell, "services": services, "stages": stages}))
    else:
        _print_table(bus.cell, services)
        print_stage_table(stages)
    return 0


def _collect_stats(stats: dict[str, dict[str, int]], data: bytes) -> None:
    try:
        message = decode(ServiceStats, data)
    except ContractError:
        return
    stats[message.service] = message.counters


def _print_table(cell: str, services: dict[str, dict[str, int]]) -> None:
    if not services:
        print(f"no live services in cell {cell}")
        return
    columns = sorted({name for counters in services.values() for name in counters})
    print("service".ljust(12) + "".join(c.rjust(18) for c in columns))
    for name, counters in services.items():
        print(name.ljust(12) + "".join(str(counters.get(c, "-")).rjust(18) for c in columns))


def pub_command(args: argparse.Namespace) -> int:
    from shared.bus import KeyPublishers

    message_type = message_type_for_key(args.key)
    try:
        payload: Any = json.loads(args.payload)
    except json.JSONDecodeError as error:
        raise ContractError(f"payload is not JSON: {error}") from None
    if not isinstance(payload, dict):
        raise ContractError("payload must be a JSON object")
    now = time.time()
    payload = {"v": 1, "seq": 0, "stamp": now, "origin": now, **payload}
    message = message_type.from_wire(payload)
    _, session = _open(args)
    try:
        publishers = KeyPublishers(session, [args.key])
        wait_for_listeners(publishers, args.wait_subscribers, "pub")
        publishers.put(args.key, encode(message))
    finally:
        session.close()
    if args.json:
        print(json.dumps({"key": args.key, "payload": message.to_wire()}))
    return 0

