"""mocap: the receiver's hands onto the bus, from a synthetic person, a replay or OptiTrack.

Publishes ``mocap/receiver``: by default (``mocap.clock``) one frame per ``robot/state``,
at the state's simulated time, so the simulated person keeps the simulated robot's pace
however fast the machine runs the physics (``shared.mocap.clock``); with ``--clock wall``
(always with OptiTrack) at the control rate by the wall clock. The synthetic reactive
receiver sees the object through ``robot/state`` (it reaches for the object
where it is and lets the robot's release end its hold); with ``varied`` it is a
new, seeded person at every ``event/handover_start``. Stale or missing frames
are counted and not published: downstream services then hold, rather than act
on old positions. With OptiTrack, the client's own counts (frames, untracked,
malformed, stale events) appear in the stats as ``natnet_*``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from typing import Any

from shared.contract import HandoverStart, RobotState

HELP = "receiver hands: synthetic reactive receiver (default), demo replay or OptiTrack NatNet -> mocap/receiver"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--source", choices=("synthetic", "replay", "replay-reach", "natnet"), default=None)
    parser.add_argument("--receiver-height", type=float, default=None, metavar="M",
                        help="receiver's stature in metres: the synthetic receiver's (default: varied 1.55-1.95); "
                             "with natnet or a replay without anthropometrics, the person's, sent as height_m so "
                             "the hsmm planner meets them at their height")
    parser.add_argument("--seed", type=int, default=None, help="seed of the varied receivers")
    parser.add_argument("--demo", default=None, metavar="FILE", help="dataset CSV take to replay")
    parser.add_argument("--receiver-demo", default=None, metavar="FILE",
                        help="replay this take's receiver reach each handover, then a synthetic receiver takes hold")
    parser.add_argument("--natnet-server", default=None, metavar="ADDR", help="Motive host (implies --clock wall)")
    parser.add_argument("--clock", choices=("sim", "wall"), default=None,
                        help="sim: a frame per robot/state at its simulated time (default, but for natnet); "
                             "wall: at the control rate by the wall clock")


def _config(tree: dict[str, Any], args: argparse.Namespace):
    from services.mocap.sources import MocapConfig
    from shared.config import section

    config = section(tree, "mocap", MocapConfig)
    flags = {
        "source": args.source or ("replay-reach" if args.receiver_demo else "replay" if args.demo else None),
        "receiver_height_m": args.receiver_height,
        "seed": args.seed,
        "demo": args.receiver_demo or args.demo,
        "clock": args.clock,
    }
    config = dataclasses.replace(config, **{k: v for k, v in flags.items() if v is not None})
    if args.natnet_server:
        natnet = dataclasses.replace(config.natnet, server_address=args.natnet_server)
        config = dataclasses.replace(config, source="natnet", natnet=natnet, clock=args.clock or "wall")
    return config


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.mocap.feed import MocapFeed
    from services.mocap.sources import build_source
    from shared.config import section
    from shared.contract import ReceiverHands
    from shared.episode import EpisodeGate
    from shared.runtime import ControlConfig, Ticker, service_node

    config = _config(tree, args)
    control = section(tree, "control", ControlConfig)
    source = build_source(config)
    gate = EpisodeGate()
    with service_node("mocap", tree) as node:
        node.subscribe(RobotState)
        node.subscribe(HandoverStart)
        feed = MocapFeed(source, config, publish=node.publisher(ReceiverHands), counters=node.counters)
        ticker = Ticker(control.period_s, catch_up_s=control.catch_up_s)
        try:
            while not node.stop.is_set():
                # on the robot's clock the inputs never end early: each state is the next tick
                until_s = None if feed.on_robot_clock else ticker.next_s
                for message in gate.screen(node.messages(until_s=until_s), node.counters):
                    match message:
                        case HandoverStart() as announced:
                            feed.on_handover_start(announced)
                        case RobotState() as state:
                            feed.on_state(state)
                if not feed.on_robot_clock:
                    feed.emit(time.monotonic())
                    ticker.advance_counted(node.counters)
        finally:
            feed.close()
    return 0
