"""franka: two real Franka arms (or franky-sim) in place of ``sim``.

``robot/command`` in, streamed to each arm through its own franky connection
(``services.franka.arm``) under the driver's own limits and watchdog
(``shared.franka.ArmLimiter``: one reference for both arms, so any slow-down acts on
both alike and the hands keep their distance); ``robot/state`` out at the control rate from the
*measured* joints, the TCPs through the cell's kinematic model, the hands' widths,
and holds from the hands and the mocap (``shared.franka.CellObserver``). Like
``sim`` it runs the handovers: it arms the cell (holding posture, hands closed),
announces ``event/handover_start``, judges the handover by the simulated cell's rule
and announces ``event/handover_end``. Its own events: ``event/franka_stream``
(an arm stopped on a silent command stream, or resumed), ``event/franka_connection``
(an arm or hand lost or regained) and ``event/franka_fault`` (a wrong robot model).
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import logging
import threading
from typing import Any

HELP = "two Franka arms through franky (libfranka): robot/command -> arms, measured robot/state"
LOG = logging.getLogger("handover.franka")
SIDES = ("left", "right")
_SHUTDOWN_S = 3.0  # the links' brake (1 s) and their connections' close


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--left", default=None, metavar="HOST", help="left arm's FCI address (franka.left_host)")
    parser.add_argument("--right", default=None, metavar="HOST", help="right arm's FCI address (franka.right_host)")
    parser.add_argument("--objects", default=None, help="comma-separated objects to hand over in turn "
                        "(default: episode.objects)")


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    import queue
    import time

    import numpy as np

    from services.franka.arm import ArmLink, CellStream, HandLink
    from services.franka.cell import holding_postures, tcp_poses
    from services.sim.adapter import state_message
    from shared.config import section
    from shared.contract import (FrankaConnection, FrankaFault, FrankaStream, HandoverEnd, HandoverStart,
                                 HandoverStartDetail, ReceiverHands, RobotCommand, RobotState)
    from shared.episode import EpisodeGate
    from shared.sim.episode import EpisodeConfig, EpisodeReport
    from shared.gripper_policy import GripperConfig
    from shared.franka import CellEpisodes, CellObserver, CellPhase, FrankaConfig, Measured, Started
    from shared.robot import MountConfig
    from shared.robot.franka_limits import for_model, franka_model
    from shared.runtime import ControlConfig, Ticker, service_node

    config = section(tree, "franka", FrankaConfig)
    hosts = {"left": args.left or config.left_host, "right": args.right or config.right_host}
    config = dataclasses.replace(config, left_host=hosts["left"], right_host=hosts["right"])
    mount = section(tree, "robot", MountConfig)
    model = franka_model(mount.model)
    episode = section(tree, "episode", EpisodeConfig)
    if args.objects:
        episode = dataclasses.replace(episode, objects=tuple(args.objects.split(",")))
    period_s = section(tree, "control", ControlConfig).period_s
    closed_m = section(tree, "gripper", GripperConfig).closed_m
    fk = tcp_poses(mount)
    episodes = CellEpisodes(episode, itertools.cycle(episode.objects), holding_postures(tree, mount),
                            tolerance_rad=config.arm_tolerance_rad)
    observer = CellObserver(episodes.obj, touch_m=config.receiver_touch_m)
    reports: queue.Queue[tuple[str, dict]] = queue.Queue()
    report = lambda kind, detail: reports.put((kind, detail))  # noqa: E731 (called from the arm threads)
    stream = CellStream(for_model(model), config, arms=len(SIDES))
    arms = {side: ArmLink(side, hosts[side], model, for_model(model), config, report, stream, index)
            for index, side in enumerate(SIDES)}
    hands = {side: HandLink(side, hosts[side], config, report) for side in SIDES}
    stop = threading.Event()
    threads = [threading.Thread(target=link.run, args=(stop,), name=f"franka-{kind}-{side}", daemon=True)
               for kind, links in (("arm", arms), ("hand", hands)) for side, link in links.items()]
    gate = EpisodeGate()
    receiver: tuple[np.ndarray, np.ndarray] | None = None
    tracked_object = None
    stream_state = dict.fromkeys(SIDES, "holding")
    with service_node("franka", tree) as node:
        node.subscribe(RobotCommand)
        node.subscribe(ReceiverHands)
        publish_state = node.publisher(RobotState)
        announce_start = node.publisher(HandoverStart)
        announce_end = node.publisher(HandoverEnd)
        events = {kind: (event, node.publisher(event)) for event in (FrankaStream, FrankaConnection, FrankaFault)
                  for kind in [event.TOPIC.rsplit("/", 1)[1]]}
        for thread in threads:
            thread.start()
        LOG.info("driving %s arms: left %s, right %s", model.value, hosts["left"], hosts["right"])
        ticker = Ticker(period_s)
        try:
            while not node.stop.is_set():
                for message in node.messages(until_s=ticker.next_s):
                    match message:
                        case RobotCommand(q=q, gripper=gripper) if episodes.phase is CellPhase.HANDING:
                            if not gate.admits(message):
                                node.counters.add("from_previous_handover")
                                continue
                            if not stream.offer(q, time.monotonic()):
                                node.counters.add("not_connected")
                            for i, side in enumerate(SIDES):
                                hands[side].target(gripper[i])
                        case RobotCommand():
                            node.counters.add("ignored_while_arming")
                        case ReceiverHands(left=left, right=right, object=obj):
                            receiver = (np.array(left), np.array(right))
                            tracked_object = None if obj is None else np.array(obj)
                _announce(reports, events)
                if any(arm.fault for arm in arms.values()):
                    break
                if episodes.phase is CellPhase.ARMING:
                    stream.offer(episodes.target_q, time.monotonic())
                    for side in SIDES:
                        hands[side].target(closed_m)
                readings = [arms[s].reading() for s in SIDES]
                hand_readings = [hands[s].reading() for s in SIDES]
                if any(r is None for r in readings) or any(h is None for h in hand_readings):
                    node.counters.add("state_unavailable")
                else:
                    _announce_streams(arms, readings, stream_state, events)
                    q = np.concatenate([r.q for r in readings])
                    measured = Measured(
                        time_s=time.monotonic(), q=q, dq=np.concatenate([r.dq for r in readings]),
                        T_world_tcp=fk(q), gripper_m=np.array([h.width_m for h in hand_readings]),
                        grasped=tuple(h.grasped for h in hand_readings))
                    state = observer.observe(measured, receiver, tracked_object)
                    publish_state.put(state_message(state))
                    happened = episodes.update(state)
                    if isinstance(happened, Started):
                        observer.reset(happened.obj)
                        obj = happened.obj
                        depth_m, width_m, height_m = obj.size_m
                        gate.start(announce_start.put(HandoverStart(detail=HandoverStartDetail(
                            index=happened.index, object=obj.name, grip_width_m=obj.grip_width_m,
                            shape=obj.shape.value, depth_m=depth_m, width_m=width_m, height_m=height_m))))
                        LOG.info("handover %d: %s", happened.index, obj.name)
                    elif isinstance(happened, EpisodeReport):
                        announce_end.put(HandoverEnd(detail=happened.detail()))
                        LOG.info("handover %d %s after %.1f s", happened.index, happened.outcome,
                                 happened.duration_s)
                        observer.reset(episodes.obj)
                for side in SIDES:
                    for name, value in arms[side].counts.as_dict().items():
                        node.counters.set(f"{side}_{name}", value)
                    node.counters.set(f"{side}_overruns", arms[side].overruns)
                    node.counters.set(f"{side}_hand_failed", hands[side].failed_orders)
                ticker.advance_counted(node.counters)
        finally:
            stop.set()
            deadline_s = time.monotonic() + _SHUTDOWN_S
            for thread in threads:  # a link blocked in franky (its robot gone) is left behind
                thread.join(timeout=max(0.0, deadline_s - time.monotonic()))
            _announce(reports, events)
    fault = next((arm.fault for arm in arms.values() if arm.fault), None)
    if fault is not None:
        raise fault
    return 0


def _announce(reports, events) -> None:
    """Publish what the arm and hand threads reported (they must not touch the bus)."""
    while not reports.empty():
        kind, detail = reports.get()
        event_type, publisher = events[kind]
        publisher.put(event_type(detail=detail))


def _announce_streams(arms, readings, stream_state: dict[str, str], events) -> None:
    """``event/franka_stream`` when an arm's stream goes silent (the watchdog stops it) or resumes."""
    event_type, publisher = events["franka_stream"]
    for side, reading in zip(SIDES, readings):
        now = "following" if reading.setpoint.following else "holding"
        if now != stream_state[side]:
            stream_state[side] = now
            detail = {"arm": side, "state": "resumed" if now == "following" else "stopped",
                      "watchdog_stops": arms[side].counts.watchdog_stops}
            publisher.put(event_type(detail=detail))
