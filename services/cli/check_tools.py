"""``handover check`` and ``handover export``: a recording as a regression test, and as a Foxglove file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from services.cli.output import json_line

EXIT_DIVERGED = 1


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    from shared.recording.check import DEFAULT_TOLERANCE

    check = subparsers.add_parser(
        "check", help="rebuild hsmm/baseline, grip and ik from a recording offline and compare their outputs")
    check.add_argument("file", type=Path, help="MCAP recording of a running cell")
    check.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE,
                       help=f"largest accepted difference per field (default {DEFAULT_TOLERANCE})")
    check.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="change the recorded configuration of every service, e.g. --set hsmm.max_speed_mps=1.0")
    check.add_argument("--json", action="store_true", help="one JSON object on stdout")
    check.set_defaults(handler=check_command)

    export = subparsers.add_parser("export", help="write a recording as a file Foxglove displays (JSON schemas, 3-D view)")
    export.add_argument("file", type=Path, help="MCAP recording")
    export.add_argument("--foxglove", type=Path, required=True, metavar="OUT.mcap", help="the file to write")
    export.add_argument("--json", action="store_true", help="one JSON object on stdout")
    export.set_defaults(handler=export_command)


def check_command(args: argparse.Namespace) -> int:
    from shared.recording.check import check_recording
    from shared.runtime import configure_logging

    configure_logging()
    report = check_recording(args.file, tolerance=args.tolerance, overrides=args.overrides,
                             progress=not args.json and sys.stderr.isatty())
    if args.json:
        print(json_line(report.as_dict()))
    else:
        print_report(report)
    return 0 if report.ok else EXIT_DIVERGED


def print_report(report) -> None:
    """The human view: one line per stage, the problems, the verdict."""
    print(f"{report.path}: {report.checked} outputs rebuilt, tolerance {report.tolerance:g}")
    for stage in report.stages:
        stats = stage.stats
        skipped = sum(stage.skipped.values())
        print(f"  {stage.service:<9} handover/{stage.cell}/{stage.topic:<14} {stats.compared:>6} checked"
              f" {skipped:>5} skipped  max {stats.max:.3g}  p99 {stats.p99:.3g}"
              f"  {'ok' if stats.first is None else 'DIVERGED'}")
        for reason, count in stage.skipped.items():
            print(f"      skipped {count}: {reason}")
    for problem in report.problems:
        print(f"  note: {problem}")
    first = report.first_diverging
    if first is not None:
        divergence = first.stats.first
        print(f"first diverging stage: {first.service} (handover/{first.cell}/{first.topic}) at seq {divergence.seq},"
              f" origin {divergence.origin:.6f}: {divergence.field} differs by {divergence.difference:.3g}"
              f" (recorded {divergence.recorded}, rebuilt {divergence.other})")
    elif report.ok:
        print("every checked output rebuilt within tolerance")
    else:
        print("nothing could be checked")


def export_command(args: argparse.Namespace) -> int:
    from shared.recording.foxglove_export import export_foxglove
    from shared.runtime import configure_logging

    configure_logging()
    summary = export_foxglove(args.file, args.foxglove)
    if args.json:
        print(json_line(summary.as_dict()))
        return 0
    print(f"wrote {sum(summary.messages.values())} messages on {len(summary.messages)} topics to {summary.path}")
    for key, count in sorted(summary.skipped_invalid.items()):
        print(f"  left out {count} invalid payloads of {key}")
    if summary.truncated:
        print(f"  note: {summary.truncated}")
    return 0


def live_replay_command(args: argparse.Namespace) -> int:
    """``replay --sources-only [--check]``: sources into the live cell, outputs compared on request."""
    import threading

    from shared.bus import BusConfig, open_client_session
    from shared.config import config_from_args
    from services.cli.demo.cell import wait_for_services
    from shared.errors import ConfigError
    from shared.recording.live_check import DEFAULT_LIVE_TOLERANCE, live_check, pipeline_services
    from shared.runtime import stop_on_signals

    if args.check and not args.sources_only:
        raise ConfigError("--check compares live outputs with recorded ones: it needs --sources-only")
    bus = BusConfig.from_tree(config_from_args(args))
    session = open_client_session(bus)
    stop = threading.Event()
    stop_on_signals(stop)
    try:
        if args.check:
            wait_for_services(session, bus.cell, pipeline_services(args.file), timeout_s=60.0)
        report = live_check(args.file, session, bus.cell, speed=args.speed, should_stop=stop.is_set,
                            tolerance=DEFAULT_LIVE_TOLERANCE if args.tolerance is None else args.tolerance,
                            live_out=args.live_out, wait_subscribers_s=args.wait_subscribers)
    finally:
        session.close()
    if not args.check:
        result = {"file": str(args.file), "sent": report.sent}
        print(json_line(result) if args.json else f"replayed {report.sent} source messages from {args.file}")
        return 0
    if args.json:
        print(json_line(report.as_dict()))
    else:
        print(f"{report.path}: {report.sent} source messages replayed, tolerance {report.tolerance:g} (p99)")
        for topic, stage in report.stages.items():
            stats = stage.stats
            print(f"  {topic:<14} {stats.compared:>5}/{stage.recorded:<5} matched  max {stats.max:.3g}"
                  f"  p99 {stats.p99:.3g}  same state {stage.same_state}  flags differ {stage.flags_differ}"
                  f"  {'ok' if stage.ok() else 'DIFFERS'}")
        for problem in report.problems:
            print(f"  note: {problem}")
        exact = report.exact
        print(f"live outputs rebuilt from the inputs they name: {exact.checked} checked, "
              f"{'exact' if exact.ok else 'NOT exact'}")
        if not exact.ok:
            print_report(exact)
    return 0 if report.ok else EXIT_DIVERGED
