"""franky-sim for the cell: two FR3s behind the libfranka robot and gripper protocol.

``python -m services.franka.simulator [--hosts 127.0.0.2,127.0.0.3]`` serves one
simulated arm per loopback address (libfranka's ports 1337/1338 are fixed, so each
arm needs its own address) until SIGINT/SIGTERM. It is what the tests, the benchmark
and ``handover demo --robot franka-sim`` drive instead of real arms.

Why not franky-sim's own ``franky-sim`` command: it serves one robot, picks its
backend by trial (the default tries one that is not installed), and paces its 1 kHz
loop with relative sleeps, which runs at 0.8-0.9x real time here. This loop sleeps
to absolute deadlines (re-anchored when more than 50 ms late, counted), so simulated
time keeps up with the wall clock the driver streams against.

Each arm runs in its own process: franky-sim steps in Python, and one arm's tick (its
physics, protocol and joint controller) took 1.1 ms of CPU under a streaming client on
a 2.0 GHz 2-core machine (0.8x real time on a core of its own), so two arms in one loop
fall far behind the wall clock (0.35x there under the driver). The
arms stand upright, each alone in its own scene: the cell's mount exists only in the
driver's kinematics, so these tests exercise the joint stream, not gravity on the
inverted mount.
"""

from __future__ import annotations

import argparse
import multiprocessing
import signal
import sys
import threading
import time
from collections.abc import Sequence

DEFAULT_HOSTS = ("127.0.0.2", "127.0.0.3")
TICK_S = 0.001  # franky-sim steps its physics and the protocol at 1 kHz
_REANCHOR_S = 0.05
_START_TIMEOUT_S = 60.0
_REPORT_S = 1.0  # a second of wall clock in which simulated time fell behind is reported
_SLOW_FACTOR = 0.9


def serve(host: str, stop, *, ready=lambda: None) -> tuple[int, float]:
    """Run one simulated arm on ``host`` until ``stop`` is set; returns how often the loop
    re-anchored and the real-time factor (simulated over wall-clock time)."""
    from franky_sim import SimulationServer
    from franky_sim.mujoco_simulator import MujocoSimulator

    late = 0
    with MujocoSimulator() as sim:
        sim.add_robot()
        with SimulationServer(sim, hostname_candidates=[host]) as server:
            bound = [robot.hostname for robot in sim.robots]
            if bound != [host]:
                raise OSError(f"franky-sim bound {bound}, expected {host} (address in use?)")
            ready()
            deadline = started = window_start = time.monotonic()
            ticks = window_ticks = 0
            while not stop.is_set():
                for robot_server in server.robot_servers:
                    robot_server.process_commands()
                sim.step()
                for robot_server in server.robot_servers:
                    robot_server.send_state()
                ticks += 1
                window_ticks += 1
                now = time.monotonic()
                if now - window_start >= _REPORT_S:
                    factor = window_ticks * TICK_S / (now - window_start)
                    if factor < _SLOW_FACTOR:  # the driver streams against the wall clock
                        print(f"franky-sim {host} at {factor:.2f}x real time for {now - window_start:.1f} s "
                              f"({now - started:.1f} s after start)", file=sys.stderr, flush=True)
                    window_start, window_ticks = now, 0
                deadline += TICK_S
                wait_s = deadline - now
                if wait_s > 0:
                    time.sleep(wait_s)
                elif wait_s < -_REANCHOR_S:
                    deadline = time.monotonic()
                    late += 1
    return late, ticks * TICK_S / max(time.monotonic() - started, 1e-9)


def _arm_process(host: str, stop, ready) -> None:
    """A child's body: serve one arm; the parent alone handles the signals."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    late, factor = serve(host, stop, ready=ready.set)
    print(f"franky-sim {host} stopped; loop re-anchored {late} times; real-time factor {factor:.3f}",
          file=sys.stderr, flush=True)


def serve_arms(hosts: Sequence[str], stop: threading.Event, *, ready=lambda: None) -> int:
    """One process per arm until ``stop``; ``ready()`` once every arm serves. Returns the
    exit status: 1 when an arm failed to start or ended early (its error is on stderr)."""
    context = multiprocessing.get_context("spawn")  # never fork a process that has threads
    halt = context.Event()
    arms = {host: context.Event() for host in hosts}
    processes = [context.Process(target=_arm_process, args=(host, halt, up), name=f"franky-sim {host}")
                 for host, up in arms.items()]
    for process in processes:
        process.start()
    deadline = time.monotonic() + _START_TIMEOUT_S
    announced, status = False, 0
    while not stop.is_set():
        ended = [process.name for process in processes if not process.is_alive()]
        if ended or (not announced and time.monotonic() > deadline):
            what = ("ended early" if announced else "did not start" if ended
                    else f"did not serve within {_START_TIMEOUT_S:.0f} s")
            print(f"{', '.join(ended) or 'franky-sim'} {what}: see above", file=sys.stderr, flush=True)
            status = 1
            break
        if not announced and all(up.is_set() for up in arms.values()):
            ready()
            announced = True
        stop.wait(0.05)
    halt.set()
    for process in processes:
        process.join(timeout=10)
        if process.is_alive():
            process.kill()
    return status


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m services.franka.simulator", description=__doc__.splitlines()[0])
    parser.add_argument("--hosts", default=",".join(DEFAULT_HOSTS),
                        help="comma-separated loopback addresses, one arm each (default: %(default)s)")
    args = parser.parse_args(argv)
    hosts = tuple(dict.fromkeys(h.strip() for h in args.hosts.split(",") if h.strip()))
    if not hosts:
        parser.error("--hosts names no address")
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    return serve_arms(hosts, stop, ready=lambda: print(f"franky-sim ready on {', '.join(hosts)}", flush=True))


if __name__ == "__main__":
    raise SystemExit(main())
