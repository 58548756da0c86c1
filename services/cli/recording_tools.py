"""``record``, ``replay`` and ``info``: MCAP recordings of the bus."""

from __future__ import annotations

import argparse
import json
import threading
from pathlib import Path

import services.recorder as recorder
from services.cli.bus_tools import add_subscriber_wait, wait_for_listeners
from shared.config import add_config_args, config_from_args
from shared.runtime import configure_logging, stop_on_signals


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    record = subparsers.add_parser("record", help=recorder.HELP)
    recorder.add_arguments(record)
    add_config_args(record)
    record.set_defaults(handler=record_command)

    replay = subparsers.add_parser("replay", help="publish a recording back onto the bus")
    replay.add_argument("file", type=Path, help="MCAP recording")
    replay.add_argument("--speed", type=float, default=1.0, help="playback speed factor")
    replay.add_argument("--keys", default=None, help="only keys matching this key expression")
    replay.add_argument("--sources-only", action="store_true",
                        help="replay only mocap/receiver, robot/state and event/handover_start, into --cell")
    replay.add_argument("--check", action="store_true",
                        help="with --sources-only: compare the live hsmm/baseline, grip and ik outputs with the recording")
    replay.add_argument("--tolerance", type=float, default=None,
                        help="with --check: largest accepted p99 difference per stage (default 0.05)")
    replay.add_argument("--live-out", type=Path, default=None, metavar="FILE",
                        help="with --check: keep the live session (sources sent, outputs received) as MCAP")
    replay.add_argument("--json", action="store_true", help="one JSON object on stdout")
    add_subscriber_wait(replay)
    add_config_args(replay)
    replay.set_defaults(handler=replay_command)

    info = subparsers.add_parser("info", help="summarise a recording (keys, counts, rates)")
    info.add_argument("file", type=Path, help="MCAP recording")
    info.add_argument("--json", action="store_true", help="one JSON object on stdout")
    info.set_defaults(handler=info_command)


def record_command(args: argparse.Namespace) -> int:
    configure_logging()
    return recorder.run(config_from_args(args), args)


def replay_command(args: argparse.Namespace) -> int:
    from shared.bus import BusConfig, KeyPublishers, open_client_session
    from shared.recording import read_samples, replay

    configure_logging()
    if args.sources_only or args.check:
        from services.cli.check_tools import live_replay_command

        return live_replay_command(args)
    samples = list(read_samples(args.file, args.keys))
    session = open_client_session(BusConfig.from_tree(config_from_args(args)))
    stop = threading.Event()
    stop_on_signals(stop)
    try:
        publishers = KeyPublishers(session, (sample.key for sample in samples))
        wait_for_listeners(publishers, args.wait_subscribers, "replay")
        sent = replay(samples, publishers.put, speed=args.speed, should_stop=stop.is_set)
    finally:
        session.close()
    result = {"file": str(args.file), "sent": sent}
    print(json.dumps(result) if args.json else f"replayed {sent} messages from {args.file}")
    return 0


def info_command(args: argparse.Namespace) -> int:
    from shared.recording import summarize

    summary = summarize(args.file).as_dict()
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{summary['path']}: {summary['messages']} messages over {summary['duration_s']} s"
          + (" (truncated: its writer stopped without closing it; every whole record is here)"
             if summary["truncated"] else ""))
    for key, channel in summary["channels"].items():
        print(f"  {key:<45} {channel['messages']:>8} msgs {channel['rate_hz']:>8} Hz"
              f" {channel['invalid']:>6} invalid")
    return 0
