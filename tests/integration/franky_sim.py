"""Helpers for the franka tests: franky-sim as a subprocess, a bus probe that streams commands."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from shared.bus import BusConfig, Node
from shared.contract import Event, RobotCommand, RobotState

from tests.conftest import REPO


_SLOW = re.compile(r"at ([0-9.]+)x real time for ([0-9.]+) s \(([0-9.]+) s after start\)")


class FrankySim:
    """``python -m services.franka.simulator`` on the given loopback addresses."""

    def __init__(self, hosts: tuple[str, ...]) -> None:
        self.hosts = hosts
        self.process: subprocess.Popen | None = None
        self.started_s = 0.0  # when it began serving (monotonic): its log's times count from here
        self._log_start = 0  # where this start's lines begin in the log (a restart appends to it)
        # Its stderr goes to a file, not a pipe: a pipe nobody reads fills and then blocks
        # the simulator's 1 kHz loop, and the file says afterwards when it ran slow
        # (it is deleted with this object).
        self.log = tempfile.NamedTemporaryFile("w+", prefix="franky-sim-", suffix=".log")

    def start(self, timeout_s: float = 60.0) -> None:
        """Start and wait for it to serve; skip the test (with franky-sim's words) if it cannot."""
        try:
            import franky  # noqa: F401
            import franky_sim  # noqa: F401
        except ImportError as error:
            pytest.skip(f"franky-sim or franky is not installed: {error}")
        self.log.flush()
        self._log_start = Path(self.log.name).stat().st_size
        self.process = subprocess.Popen(
            [sys.executable, "-m", "services.franka.simulator", "--hosts", ",".join(self.hosts)],
            cwd=REPO, stdout=subprocess.PIPE, stderr=self.log, text=True)
        ready = threading.Event()
        threading.Thread(target=lambda: (self.process.stdout.readline(), ready.set()), daemon=True).start()
        deadline = time.monotonic() + timeout_s
        while not ready.wait(0.1):
            if self.process.poll() is not None:
                reason = self.said().splitlines()[-1:] or ["no output"]
                pytest.skip(f"franky-sim did not start on {self.hosts}: {reason[0]}")
            if time.monotonic() > deadline:
                self.stop()
                pytest.skip(f"franky-sim did not serve on {self.hosts} within {timeout_s} s")
        self.started_s = time.monotonic()

    def said(self) -> str:
        """What franky-sim wrote to stderr so far (errors, stretches slower than real time)."""
        self.log.flush()
        return Path(self.log.name).read_text().strip()

    def slowest_factor(self, since_s: float, until_s: float) -> float | None:
        """The lowest real-time factor franky-sim reported for a second of wall clock that
        overlaps [since_s, until_s] (monotonic), or None if it kept up (>= 0.9x) throughout.
        On a loaded 2-core machine its Python 1 kHz loop falls behind the wall clock the
        driver streams against, and no driver can track in wall-clock time then."""
        self.log.flush()
        with open(self.log.name) as log:
            log.seek(self._log_start)
            since_start = log.read()
        factors = [float(factor) for factor, length, after in _SLOW.findall(since_start)
                   if self.started_s + float(after) - float(length) < until_s
                   and self.started_s + float(after) > since_s]
        return min(factors, default=None)

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process = None


@dataclass
class Trace:
    """What the probe saw: measured states (receive time, message) and events."""

    states: list[tuple[float, RobotState]] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)

    def events_of(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]

    def q_between(self, start_s: float, end_s: float, *, stamps: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(times, q (n, 14)) of the states received in [start_s, end_s) (monotonic clock).

        With ``stamps`` the times are the states' own stamps (the driver's clock when it
        published them): evenly spaced, unlike receive times, which bunch on a loaded bus.
        """
        rows = [(s.stamp if stamps else t, s.q) for t, s in self.states if start_s <= t < end_s]
        return np.array([t for t, _ in rows]), np.array([q for _, q in rows])

    def q_stamped(self, start_s: float, end_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(stamps, q (n, 14)) of the states the driver stamped in [start_s, end_s) (wall
        clock): when the arms were where they were, however late the probe received it."""
        rows = [(s.stamp, s.q) for _, s in self.states if start_s <= s.stamp < end_s]
        return np.array([t for t, _ in rows]), np.array([q for _, q in rows])


class Probe:
    """A bus participant that records ``robot/state`` and events and can stream commands."""

    def __init__(self, endpoint: str, cell: str) -> None:
        self.node = Node("probe", BusConfig(cell=cell, connect=(endpoint,)))
        self.trace = Trace()
        self._lock = threading.Lock()
        self._command: Callable[[float], tuple[np.ndarray, list[float]]] | None = None
        self._stop = threading.Event()

    def __enter__(self) -> Probe:
        self.node.__enter__()
        self.node.subscribe(RobotState)
        for kind in ("handover_start", "handover_end", "franka_stream", "franka_connection", "franka_fault"):
            self.node.subscribe(Event, kind)
        self._publish = self.node.publisher(RobotCommand)
        self._threads = [threading.Thread(target=self._record, daemon=True),
                         threading.Thread(target=self._stream, daemon=True)]
        for thread in self._threads:
            thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=2)
        self.node.close()

    def stream(self, command: Callable[[float], tuple[np.ndarray, list[float]]] | None) -> None:
        """Publish ``command(t)`` (q (14,), gripper [2]) at 50 Hz from now on, ``t`` the wall
        clock when it is sent (the clock of the states' stamps); None stops."""
        with self._lock:
            self._command = command

    def wait_for(self, predicate: Callable[[Trace], bool], timeout_s: float, what: str) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                if predicate(self.trace):
                    return
            time.sleep(0.05)
        raise AssertionError(f"{what} did not happen within {timeout_s} s")

    def latest_state(self) -> RobotState:
        self.wait_for(lambda trace: bool(trace.states), 30.0, "a robot/state")
        with self._lock:
            return self.trace.states[-1][1]

    def _record(self) -> None:
        while not self._stop.is_set():
            received = self.node.receive(0.1)
            if received is None:
                continue
            with self._lock:
                if isinstance(received.message, RobotState):
                    self.trace.states.append((time.monotonic(), received.message))
                elif isinstance(received.message, Event):
                    self.trace.events.append(received.message)

    def _stream(self) -> None:
        next_s = time.monotonic()
        while not self._stop.is_set():
            with self._lock:
                command = self._command
            if command is not None:
                q, gripper = command(time.time())
                self._publish.put(RobotCommand(q=np.asarray(q).tolist(), gripper=list(gripper)))
            next_s += 0.02
            time.sleep(max(0.0, next_s - time.monotonic()))
