"""mocap: the receiver's hands onto the bus, from a synthetic person, a replay or OptiTrack.

Publishes ``mocap/receiver`` at the control rate. The synthetic reactive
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

import numpy as np

from shared.contract import HandoverStart, RobotState
from shared.mocap import ObjectObservation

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
    parser.add_argument("--natnet-server", default=None, metavar="ADDR", help="Motive host")


def _config(tree: dict[str, Any], args: argparse.Namespace):
    from services.mocap.sources import MocapConfig
    from shared.config import section

    config = section(tree, "mocap", MocapConfig)
    flags = {
        "source": args.source or ("replay-reach" if args.receiver_demo else "replay" if args.demo else None),
        "receiver_height_m": args.receiver_height,
        "seed": args.seed,
        "demo": args.receiver_demo or args.demo,
    }
    config = dataclasses.replace(config, **{k: v for k, v in flags.items() if v is not None})
    if args.natnet_server:
        natnet = dataclasses.replace(config.natnet, server_address=args.natnet_server)
        config = dataclasses.replace(config, source="natnet", natnet=natnet)
    return config


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    from services.mocap.sources import build_source
    from shared.config import section
    from shared.contract import ReceiverHands
    from shared.episode import EpisodeGate
    from shared.runtime import ControlConfig, Ticker, service_node

    config = _config(tree, args)
    period_s = section(tree, "control", ControlConfig).period_s
    source = build_source(config)
    start: HandoverStart | None = None
    observation: ObjectObservation | None = None
    gate = EpisodeGate()
    with service_node("mocap", tree) as node:
        node.subscribe(RobotState)
        node.subscribe(HandoverStart)
        publish = node.publisher(ReceiverHands)
        ticker = Ticker(period_s)
        try:
            while not node.stop.is_set():
                for message in gate.screen(node.messages(until_s=ticker.next_s), node.counters):
                    match message:
                        case HandoverStart() as announced:
                            start = announced
                            source.on_handover_start(announced)
                        case RobotState() as state:
                            observation = _observe(state, start)
                frame = source.next_frame(time.monotonic(), scene=observation)
                if frame is None or frame.stale:
                    node.counters.add("stale_frames" if frame is not None else "no_frame")
                else:
                    stance = source.stance()
                    publish.put(ReceiverHands(
                        left=frame.left.tolist(),
                        right=frame.right.tolist(),
                        object=None if frame.object is None else frame.object.tolist(),
                        phase=None if frame.phase is None else str(frame.phase),
                        height_m=frame.height_m if frame.height_m is not None else config.receiver_height_m,
                        stand=None if stance is None else [stance.standing_x_m, stance.lateral_y_m],
                    ))
                for name, value in source.counts().items():
                    node.counters.set(name, value)
                if ticker.advance():
                    node.counters.add("overruns")
        finally:
            source.close()
    return 0


def _observe(state: RobotState, start: HandoverStart | None) -> ObjectObservation:
    """What the synthetic receiver sees of the object: where it is, its size, who holds it.

    Sizes come from the simulator's ``event/handover_start``; before the first one
    the robot's hand distance stands in for the width.
    """
    if start is None:
        width_m = float(np.linalg.norm(np.subtract(state.hands.left, state.hands.right)))
        depth_m, shape = 0.0, None
    else:
        width_m, depth_m, shape = start.detail.grip_width_m, start.detail.depth_m, start.detail.shape
    held_by_robot, held_by_receiver = state.held_by_robot, state.held_by_receiver
    return ObjectObservation(
        position=state.object.position,
        half_width_m=min(width_m / 2, 1.0),
        half_depth_m=min(depth_m / 2, 1.0),
        rounded=shape in ("cylinder", "sphere"),
        released=held_by_robot is not None and not any(held_by_robot),
        attached=None if held_by_receiver is None else all(held_by_receiver),
    )
