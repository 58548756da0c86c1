"""Recorder: subscribes to the cell's keys and writes every sample to MCAP."""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path
from typing import Any

HELP = "record the cell's traffic to an MCAP file (every sample, byte for byte)"
LOG = logging.getLogger("handover.recorder")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, required=True, help="MCAP file to write")
    parser.add_argument(
        "--keys", default=None, help="key expression to record (default: handover/<cell>/**)"
    )


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.recorder.provenance import ProvenanceCollector
    from shared.bus import BusConfig, Node
    from shared.recording import LoggedSample, McapLog
    from shared.recording.provenance import RECORDING_METADATA, Provenance
    from shared.runtime import stop_on_signals

    bus = BusConfig.from_tree(tree)
    keys = args.keys or f"handover/{bus.cell}/**"
    log = McapLog(args.out)
    log.write_metadata(RECORDING_METADATA, Provenance.of("recorder", tree).metadata())
    try:
        with Node("recorder", bus) as node:
            stop_on_signals(node.stop)

            def on_sample(sample) -> None:
                key = str(sample.key_expr)
                node.counters.add("received")
                log.write(LoggedSample(key, time.time_ns(), sample.payload.to_bytes()))
                node.counters.add("recorded")

            node.declare_raw_subscriber(keys, on_sample)
            collector = ProvenanceCollector(node.session, bus.cell, log)
            LOG.info("recording %s to %s", keys, args.out)
            node.stop.wait()
            collector.close()
    finally:
        log.close()
        LOG.info("wrote %d messages to %s", log.count, args.out)
    return 0
