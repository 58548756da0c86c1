"""sim: the MuJoCo cell. Both arms, grippers, the object and the receiver's hands.

Runs physics in real time, applies the newest ``robot/command``, moves the
receiver's hands to the newest ``mocap/receiver`` frame and publishes
``robot/state`` every control period. It owns the episode: it announces
``event/handover_start``, judges each handover and announces
``event/handover_end`` (succeeded, dropped or timed out), then starts the next.
Without fresh commands the arms hold their last targets, as a real position
controller would. Commands that descend from mocap frames older than the
current handover (``origin`` before its start) are still in flight from the
previous one and are ignored (``EpisodeGate``): acting on them would yank the
new object.

``--with-mocap`` runs the mocap service in this process (``services.mocap.feed``): its
synthetic person is stepped from each state, on the simulated clock as in its own
process (its frame sent right behind the state), publishes ``mocap/receiver`` and
``stats/mocap`` as ever, and moves the receiver's hands here without crossing the bus.
That saves the two deliveries a frame costs between the two processes (the state to the
person, the hands back), which at a 1 kHz control rate is a large share of a 2-core
machine (docs/topology.md). Its settings are the ``mocap``
section's (``--set mocap.seed=3``); a wall-clock source (OptiTrack) keeps its own process.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from services.mocap.sources import MocapConfig
    from shared.mocap import MocapSource

HELP = "MuJoCo simulation of both arms, the object and the receiver: robot/command -> robot/state"
LOG = logging.getLogger("handover.sim")
# Drawing what is still queued at shutdown stops after this, so the file is finished
# before a supervisor's patience ends (handover demo waits 30 s).
VIDEO_CLOSE_S = 20.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--objects", default=None, help="comma-separated objects to hand over in turn (default: episode.objects)"
    )
    parser.add_argument(
        "--video", type=Path, default=None, metavar="PATH",
        help="render offscreen (MUJOCO_GL, default egl), 640x480 from the overview camera, with the "
             "receiver drawn as a person: PATH.mp4, PATH.gif or a folder of PNG frames",
    )
    parser.add_argument("--video-fps", type=float, default=20.0, help="frames per second of --video")
    parser.add_argument(
        "--await-trials", action="store_true",
        help="start a handover only on event/trial_request (a study drives the cell; shared/sim/trials.py)",
    )
    parser.add_argument(
        "--with-mocap", action="store_true",
        help="run the mocap service (the mocap section's source, on the simulated clock) in this process; "
             "it still publishes mocap/receiver",
    )


def run(tree: dict[str, Any], args: argparse.Namespace) -> int:
    if args.video is not None:
        os.environ.setdefault("MUJOCO_GL", "egl")  # read by MuJoCo at import, below
    from services.sim.adapter import state_message
    from shared.config import section
    from shared.contract import (
        HandoverEnd, HandoverStart, HandoverStartDetail, ReceiverHands, RobotCommand, RobotState, TrialRequest,
    )
    from shared.episode import EpisodeGate
    from shared.robot import MountConfig
    from shared.robot.posture import configured_rest_posture
    from shared.runtime import ControlConfig, Ticker, host_service, service_node
    from shared.sim import SimConfig, Simulator
    from shared.sim.episode import EpisodeConfig, EpisodeMonitor
    from shared.sim.trials import TrialRequests

    if args.with_mocap:
        from services.mocap.feed import MocapFeed

    hosted_mocap = _hosted_mocap(tree) if args.with_mocap else None
    mount = dataclasses.replace(section(tree, "robot", MountConfig), collision="mesh")
    control = section(tree, "control", ControlConfig)
    period_s = control.period_s
    simulator = Simulator(dataclasses.replace(section(tree, "sim", SimConfig), mount=mount, command_period_s=period_s),
                          rest_posture_rad=configured_rest_posture(tree))
    episode = section(tree, "episode", EpisodeConfig)
    if args.objects:
        episode = dataclasses.replace(episode, objects=tuple(args.objects.split(",")))
    trials = TrialRequests(episode.objects, await_requests=args.await_trials)
    video = figure = None
    if args.video is not None:
        from services.sim.figure import FigureTracker
        from shared.sim.video import BackgroundVideo

        video = BackgroundVideo(simulator, args.video, fps=args.video_fps)
        figure = FigureTracker()
    ticks_per_frame = max(1, round(1.0 / (args.video_fps * period_s)))
    ticks_per_second = max(1, round(1.0 / period_s))
    tick = 0
    with service_node("sim", tree) as node:
        node.subscribe(RobotCommand)
        feed = None
        if hosted_mocap is None:
            node.subscribe(ReceiverHands)
        else:
            source, mocap_config = hosted_mocap
            mocap_counters = host_service(node, "mocap", tree)
            feed = MocapFeed(source, mocap_config, publish=node.publisher(ReceiverHands, service="mocap"),
                             counters=mocap_counters)
        publish_state = node.publisher(RobotState)
        announce_start = node.publisher(HandoverStart)
        announce_end = node.publisher(HandoverEnd)
        node.subscribe(TrialRequest)

        def start(index: int) -> EpisodeMonitor | None:
            if (trial := trials.next_trial()) is None:
                return None  # holding until a study requests the next trial
            name = trial.object_name
            state = simulator.reset(name)
            depth_m, width_m, height_m = simulator.obj.size_m
            announced = announce_start.put(HandoverStart(detail=HandoverStartDetail(
                index=index, object=name, grip_width_m=simulator.obj.grip_width_m,
                shape=simulator.obj.shape.value, depth_m=depth_m, width_m=width_m, height_m=height_m,
                controller=trial.controller, trial=trial.trial,
            )))
            gate.start(announced)
            if feed is not None:
                feed.on_handover_start(announced)
            LOG.info("handover %d: %s", index, name)
            return EpisodeMonitor(episode, index=index, object_name=name, start=state)

        def move_receiver(frame: ReceiverHands) -> None:
            if figure is not None:
                figure.update(frame)
            # A person who has taken the object keeps it, whatever phase the
            # source reports: only the robot's release can drop it.
            simulator.set_receiver_hands(frame.left, frame.right, grasping=True)

        gate = EpisodeGate()
        index = 0
        monitor = start(index)
        ticker = Ticker(period_s, catch_up_s=control.catch_up_s)
        while not node.stop.is_set():
            for message in gate.screen(node.messages(until_s=ticker.next_s), node.counters):
                match message:
                    case RobotCommand(q=q, gripper=gripper):
                        simulator.apply_command(q, gripper)
                    case ReceiverHands() as frame:
                        move_receiver(frame)
                    case TrialRequest(detail=detail):
                        if (problem := trials.request(detail)) is not None:
                            node.report_invalid("trial_request", problem)
            state = simulator.step(period_s)
            robot_state, hands = state_message(state, sim_time_s=(tick + 1) * period_s), None
            if feed is not None:
                mocap_counters.add("received")  # as its own process counts each state it takes
                hands = feed.frame_for(robot_state)  # sent right behind the state: one wake-up of the planner
            publish_state.put(robot_state)
            if hands is not None:
                move_receiver(feed.publish(hands))
            if video is not None and tick % ticks_per_frame == 0:
                video.capture(figure.segments())
            tick += 1
            report = None if monitor is None else monitor.update(state)
            if monitor is None:
                monitor = start(index)
            elif report is not None:
                announce_end.put(HandoverEnd(detail=report.detail()))
                LOG.info("handover %d %s after %.1f s", report.index, report.outcome, report.duration_s)
                index += 1
                monitor = start(index)
            ticker.advance_counted(node.counters)
            if tick % ticks_per_second == 0:  # simulated over wall-clock time, in thousandths
                node.counters.set("real_time_permille", round(1000 * ticker.real_time_factor))
    if feed is not None:
        feed.close()
    if video is not None:
        video.close(timeout_s=VIDEO_CLOSE_S)
        LOG.info("wrote %d video frames to %s", video.frames, args.video)
    return 0


def _hosted_mocap(tree: dict[str, Any]) -> tuple[MocapSource, MocapConfig]:
    """The mocap source ``--with-mocap`` steps here, and its settings; ConfigError for a
    source that runs on the wall clock."""
    from services.mocap.sources import MocapConfig, build_source
    from shared.config import section
    from shared.errors import ConfigError

    config = section(tree, "mocap", MocapConfig)
    if not config.on_robot_clock:
        raise ConfigError(f"--with-mocap steps the mocap source on the simulated clock; mocap.source={config.source} "
                          f"with mocap.clock={config.clock or 'wall'} runs on the wall clock: start the mocap service")
    return build_source(config), config
