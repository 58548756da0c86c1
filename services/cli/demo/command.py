"""``handover demo``: the main job. A whole cell on loopback hands objects to simulated people.

It starts the router and every service as separate processes (as compose
does), watches the bus like an external tool, and when the requested number
of handovers has ended writes ``summary.json``, ``report.png``, each
service's log, and on request an MCAP recording.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

from services.cli.output import json_line
from shared.contract import CONTROLLERS

ROBOTS = ("sim", "franka-sim")
STARTUP_S = 90.0


def add_command(subparsers: argparse._SubParsersAction) -> None:
    demo = subparsers.add_parser("demo", help="run a whole simulated cell on loopback and report")
    demo.add_argument("--handovers", type=int, default=3, help="how many handovers to run")
    demo.add_argument("--controller", choices=CONTROLLERS, default="hsmm")
    demo.add_argument("--chain", action="store_true",
                      help="run the controller, grip and ik in one process (handover run chain; docs/topology.md)")
    demo.add_argument("--mocap-in-sim", action="store_true",
                      help="run the synthetic person in the simulator's process (sim --with-mocap; docs/topology.md)")
    demo.add_argument("--robot", choices=ROBOTS, default="sim",
                      help="sim (MuJoCo cell) or franka-sim (the franka driver on franky-sim's FR3s, docs/robot.md)")
    demo.add_argument("--receiver-height", type=float, default=None, metavar="M",
                      help="receiver height in metres (default: a varied person each handover)")
    demo.add_argument("--seed", type=int, default=0, help="seed of the varied receivers")
    demo.add_argument("--receiver-demo", type=Path, default=None, metavar="FILE",
                      help="a dataset CSV take: its receiver reaches each handover until contact, then the "
                           "synthetic receiver takes hold; the summary compares the robot with that take's giver")
    demo.add_argument("--objects", default=None,
                      help="comma-separated objects (default: episode.objects; with --receiver-demo, the take's)")
    demo.add_argument("--record", type=Path, default=None, metavar="FILE", help="also write an MCAP recording")
    demo.add_argument("--video", action="store_true", help="also render <run folder>/handover.mp4 (offscreen, 640x480, 20 fps)")
    demo.add_argument("--view", action="store_true",
                      help="also serve the live 3-D view (handover run viewer) on viewer.port, this machine only")
    demo.add_argument("--out", type=Path, default=None, help="run folder (default: runs/demo-<time>)")
    demo.add_argument("--config", type=Path, default=None, help="configuration file for every service")
    demo.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                      help="override one entry for every service, e.g. --set hsmm.transfer_coupling_s=0.3")
    demo.add_argument("--json", action="store_true", help="print only the JSON summary on stdout")
    demo.set_defaults(handler=demo_command)


def demo_command(args: argparse.Namespace) -> int:
    from services.cli.demo.cell import CellError, LocalCell
    from shared.bus import BusConfig, open_client_session
    from shared.config import REPO_ROOT, load_config, section
    from shared.contract import HandoverEnd
    from shared.monitoring.monitor import CellMonitor
    from shared.monitoring.report import write_report
    from shared.monitoring.summary import summarize
    from shared.sim.episode import EpisodeConfig

    if args.handovers < 1:
        raise CellError(f"--handovers must be >= 1, got {args.handovers}")
    # SIGTERM would end the process without unwinding, leaving every service running:
    # turn it into the interrupt the cleanup below already handles.
    signal.signal(signal.SIGTERM, _interrupt)
    out = args.out or REPO_ROOT / "runs" / time.strftime("demo-%Y%m%d-%H%M%S")
    # a malformed --set fails here; an unknown key in the first service that reads it (its log tail is shown)
    tree = load_config(args.config, overrides=args.overrides)
    timeout_s = section(tree, "episode", EpisodeConfig).timeout_s
    franka = args.robot == "franka-sim"
    if franka and args.video:
        raise CellError("--video renders the MuJoCo cell; franky-sim has no cell to render")
    if franka and args.mocap_in_sim:
        raise CellError("--mocap-in-sim hosts the person in the MuJoCo simulator; with franka-sim mocap runs on its own")
    comparison = human_comparison(tree, args.controller, args.receiver_demo)
    service_args = (["--config", str(args.config)] if args.config else []) + [
        arg for override in args.overrides + (["robot.model=fr3"] if franka else []) + _replay_start(comparison)
        for arg in ("--set", override)]
    cell = LocalCell(log_dir=out / "logs", extra_args=tuple(service_args))
    mocap_args = [arg for setting in _mocap_settings(args) for arg in ("--set", setting)]
    progress = _progress(args.handovers)
    monitor = session = None
    try:
        cell.start_router()
        print(OPEN_BUS_NOTE.format(endpoint=cell.endpoint), file=sys.stderr)
        session = open_client_session(BusConfig.from_tree({**tree, "cell": cell.cell, "bus": {
            **(tree.get("bus") or {}), "connect": [cell.endpoint]}}))
        monitor = CellMonitor(session, cell.cell)
        if args.record:
            cell.start("recorder", "--out", str(args.record))
        if not args.mocap_in_sim:
            cell.start("mocap", *mocap_args)
        if args.chain:
            cell.start("chain", "--stages", f"{args.controller},grip,ik")
        else:
            for stage in (args.controller, "grip", "ik"):
                cell.start(stage)
        view_url = None
        if args.view:
            view_url, view_port = _viewer_url(tree)
            cell.start("viewer", "--port", str(view_port))
        # the simulator starts the first handover: everyone must be listening by then
        cell.wait_until_alive(session, ([] if args.mocap_in_sim else ["mocap"]) + [args.controller, "grip", "ik"]
                              + (["recorder"] if args.record else [])
                              + (["viewer"] if args.view else []))
        if view_url:
            print(f"live view: {view_url}", file=sys.stderr)
        objects = args.objects or _replayed_object(comparison)
        sim_args = ["--objects", objects] if objects else []
        if args.video:
            sim_args += ["--video", str(out / "handover.mp4")]
        if args.mocap_in_sim:
            sim_args += ["--with-mocap", *mocap_args]
        if franka:  # the driver retries until franky-sim serves
            cell._spawn("franka.simulator", [])  # noqa: SLF001 (not a bus service: no --connect)
        cell.start("franka" if franka else "sim", *sim_args)
        deadline = time.monotonic() + STARTUP_S + args.handovers * (timeout_s + 10.0)
        while (done := monitor.count(HandoverEnd)) < args.handovers:
            cell.check_alive()
            progress.update(done - progress.n)
            if time.monotonic() > deadline:
                raise CellError(f"only {done} of {args.handovers} handovers ended in time; logs in {out / 'logs'}")
            time.sleep(0.5)
        progress.update(args.handovers - progress.n)
    finally:
        # the cell first: nothing after it (a closed terminal under the progress bar,
        # a second signal) may leave its services running
        exit_codes = cell.stop(timeout_s=30.0)
        if monitor is not None:
            monitor.close()
        if session is not None:
            session.close()
        progress.close()
    summary = summarize(monitor.trace, requested=args.handovers, controller=args.controller,
                        recording=str(args.record) if args.record else None, **comparison)
    report = write_report(monitor.trace, out / "report.png",
                          title=f"{args.handovers} handovers, {args.controller} controller")
    summary.update(report=str(report) if report else None, run_folder=str(out), exit_codes=exit_codes,
                   video=str(out / "handover.mp4") if args.video else None,
                   viewer=view_url, mocap_clock=_mocap_clock(tree))
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    if args.json:
        print(json_line(summary))
    else:
        _print_table(summary)
    return 0


def _mocap_settings(args: argparse.Namespace) -> list[str]:
    """The demo's receiver flags as ``mocap`` settings, the same for the mocap service and
    for a simulator that hosts it (``--mocap-in-sim``)."""
    settings = [f"mocap.seed={args.seed}"]
    if args.receiver_height is not None:
        settings.append(f"mocap.receiver_height_m={args.receiver_height}")
    if args.receiver_demo is not None:
        settings += ["mocap.source=replay-reach", f"mocap.demo={args.receiver_demo}"]
    return settings


def _viewer_url(tree: dict) -> tuple[str, int]:
    """The live view's address: ``viewer.port`` when it is free, else any free port
    (a demo must not fail because a cell's viewer already runs here)."""
    import socket

    from services.viewer import ViewerConfig
    from shared.config import section

    config = section(tree, "viewer", ViewerConfig)
    with socket.socket() as probe:
        try:
            probe.bind((config.host, config.port))
        except OSError:
            probe.bind((config.host, 0))
        port = probe.getsockname()[1]
    return f"http://{config.host}:{port}", port


OPEN_BUS_NOTE = ("bus: {endpoint} is OPEN (no login, no access control; loopback only); "
                 "`docker compose up` runs a secured bus, see docs/security.md")


def human_comparison(tree: dict, controller: str, receiver_demo: Path | None) -> dict:
    """What the summary compares the robot with: the human reference in the model card of
    ``hsmm.model`` (for either controller: it describes the human givers, not the model) and,
    with ``receiver_demo``, that take plus the offline ``eval`` RMSE of the controller on it."""
    from shared.config import REPO_ROOT, section
    from shared.learning import load_model
    from shared.learning.likeness import HumanReference
    from shared.stages.planning import HsmmServiceConfig
    from services.mocap.sources import first_handover

    path = Path(section(tree, "hsmm", HsmmServiceConfig).model)
    model = load_model(path if path.is_absolute() else REPO_ROOT / path)
    card = model.card.get("human_reference")
    comparison: dict = {"reference": None if card is None else HumanReference.from_dict(card)}
    if receiver_demo is not None:
        from shared.learning.evaluation import evaluate_model

        replayed = first_handover(receiver_demo)
        comparison["replayed"] = replayed
        comparison["replayed_offline_rmse_m"] = float(evaluate_model(model, [replayed])[controller]["rmse_m"])
    return comparison


def _replay_start(comparison: dict) -> list[str]:
    """With a replayed take, the robot plays that take's giver: it holds the object where the
    giver held it at the start (``sim.hold_center_m``), so the path it is compared with starts
    there too and the take's receiver reaches for an object where it was recorded, and it
    meets the receiver at the height of a giver of that stature (``hsmm.giver_height_m``)."""
    replayed = comparison.get("replayed")
    if replayed is None:
        return []
    x, y, z = (round(float(v), 4) for v in replayed.object[0])
    overrides = [f"sim.hold_center_m=[{x}, {y}, {z}]"]
    if replayed.giver_height_m is not None:
        overrides.append(f"hsmm.giver_height_m={replayed.giver_height_m}")
    return overrides


def _replayed_object(comparison: dict) -> str | None:
    """The replayed take's object when the catalogue has it: where the receiver's hands stop
    depends on the object's depth, so the robot hands over what the person was given."""
    from shared.objects import object_names

    replayed = comparison.get("replayed")
    return replayed.object_name if replayed is not None and replayed.object_name in object_names() else None


def _mocap_clock(tree: dict) -> str:
    """The receiver's clock in this cell: ``sim`` (it moves by the simulated time of the
    robot's states) or ``wall``."""
    from services.mocap.sources import MocapConfig
    from shared.config import section

    return "sim" if section(tree, "mocap", MocapConfig).on_robot_clock else "wall"


def _interrupt(signum: int, frame: object) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # a second one must not cut the cleanup short
    raise KeyboardInterrupt


def _progress(total: int):
    from tqdm import tqdm

    return tqdm(total=total, desc="handovers", unit=" handover", file=sys.stderr)


def _print_table(summary: dict) -> None:
    from shared.monitoring.summary import SIM_REAL_TIME_MIN

    print(f"{'#':>3} {'object':<10} {'outcome':<10} {'duration [s]':>12} {'hold width err max [mm]':>24}"
          f" {'peak hand speed [m/s]':>22}")
    for row in summary["per_handover"]:
        print(f"{row['index']:>3} {row['object']:<10} {row['outcome']:<10} {row['duration_s']:>12.2f}"
              f" {row['robot_hold_width_error_max_m'] * 1000:>24.3f} {row['hand_speed_max_mps']:>22.2f}")
    likeness = summary.get("human_likeness")
    if likeness and likeness["n_handovers"]:
        print(f"\nlike a human giver: peak speed x{likeness['peak_speed_ratio']:.2f}, reach duration "
              f"x{likeness['reach_duration_ratio']:.2f}, giver share {likeness['giver_share']:.2f} "
              f"(human {likeness['giver_share_human']:.2f}), transfer height {likeness['transfer_height_error_m']:+.3f} m")
        if likeness.get("receiver_peak_speed_ratio") is not None:
            print(f"the receiver against the data's: peak hand speed x{likeness['receiver_peak_speed_ratio']:.2f}")
        real_time = summary.get("sim_real_time_factor")
        if real_time is not None and real_time < SIM_REAL_TIME_MIN and summary.get("mocap_clock") == "wall":
            print(f"the simulator ran at {real_time:.2f}x real time on this machine while the receiver moved by "
                  f"the wall clock: against the simulated arms the person was {1 / real_time:.1f}x faster, so the "
                  f"pace above is the machine's as much as the controller's (the default mocap.clock, sim, "
                  f"slows the person with the simulator)")
        elif real_time is not None and real_time < SIM_REAL_TIME_MIN:
            print(f"the simulator ran at {real_time:.2f}x real time: the person and the arms both moved on its "
                  f"clock, which the measures above use; latencies are wall-clock")
    replay = summary.get("replay")
    if replay and replay["path_rmse_m"] is not None:
        print(f"against {replay['demonstration']}'s giver: path RMSE {replay['path_rmse_m']:.3f} m "
              f"(offline eval {replay['offline_rmse_m']:.3f} m), DTW {replay['path_dtw_m']:.3f} m")
    latency = summary["latency_ms"]
    print(f"\n{summary['succeeded']}/{summary['handovers']} succeeded, {summary['dropped']} dropped "
          f"({summary['controller']}); end-to-end latency p50 {latency['p50']} ms, p99 {latency['p99']} ms")
    print(f"summary: {summary['run_folder']}/summary.json   report: {summary['report']}")
    if summary["recording"]:
        print(f"recording: {summary['recording']}")
    print(OPEN_BUS_NOTE.format(endpoint="the demo's loopback router"))
