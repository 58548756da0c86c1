"""Hurting a running local cell on purpose, and judging what the robot did meanwhile.

Used by the fault tests and by ``bench/bench_soak.py``: each fault is done to real
processes (``SIGKILL`` and a fresh start, ``SIGSTOP``/``SIGCONT`` for a publisher
that stalls, a burst of garbage on every key, the router killed and started again
on the same port), and the verdict comes from what the robot measured and was
commanded, as a monitor on the bus saw it.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass, field

import numpy as np
import zenoh

from services.cli.demo.cell import LocalCell
from shared.contract import (
    GripPlan,
    HandoverStart,
    HandsPlan,
    ReceiverHands,
    RobotCommand,
    RobotState,
    ServiceStats,
    topic_key,
)
from shared.monitoring.monitor import Trace

GARBAGE = (b"", b"\xc1", b"\x81\xa1v\x01", b"\xff" * 64, b"\x93\x01\x02\x03")
PIPELINE = ("mocap", "hsmm", "grip", "ik", "sim")


@dataclass
class FaultyCell:
    """A :class:`LocalCell` with per-service start arguments, so any service can come back."""

    cell: LocalCell
    args: dict[str, list[str]] = field(default_factory=dict)

    def start(self, name: str) -> None:
        self.cell.start(name, *self.args.get(name, []))

    def kill(self, name: str) -> float:
        """SIGKILL, as a crash; returns when it died [s, wall clock]."""
        process = self.cell.processes.pop(name)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=10)
        return time.time()

    def stall(self, name: str, seconds: float) -> tuple[float, float]:
        """Freeze a service (it publishes nothing, keeps its sockets) and thaw it."""
        pid = self.cell.processes[name].pid
        os.kill(pid, signal.SIGSTOP)
        stopped_s = time.time()
        time.sleep(seconds)
        os.kill(pid, signal.SIGCONT)
        return stopped_s, time.time()

    def restart_router(self, down_s: float = 1.0) -> float:
        """Kill the router and start it again on the same endpoint; returns when it is back."""
        self.kill("router")
        time.sleep(down_s)
        self.cell.start_router()
        return time.time()

    def garbage(self, session: zenoh.Session, seconds: float, rate_hz: float = 500.0) -> int:
        """Undecodable payloads on every key of the contract; returns how many were sent."""
        keys = [topic_key(self.cell.cell, t) for t in (ReceiverHands, RobotState, HandsPlan, GripPlan,
                                                        RobotCommand)]
        keys += [topic_key(self.cell.cell, HandoverStart), topic_key(self.cell.cell, ServiceStats, "ik")]
        sent = 0
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            for key in keys:
                session.put(key, GARBAGE[sent % len(GARBAGE)])
                sent += 1
            time.sleep(len(keys) / rate_hz)
        return sent


def commands_outside(trace: Trace, lower: np.ndarray, upper: np.ndarray, *, tol: float = 1e-6) -> int:
    """Robot commands with a joint target beyond the joint limits."""
    return sum(1 for seen in trace.of(RobotCommand)
               if np.any(np.asarray(seen.message.q) < lower - tol) or np.any(np.asarray(seen.message.q) > upper + tol))


def first_after(trace: Trace, message_type: type, after_s: float) -> float | None:
    """When the first message of a type arrived after ``after_s`` [s, wall clock], or None."""
    for seen in trace.of(message_type):
        if seen.received_s > after_s:
            return seen.received_s
    return None


def between(trace: Trace, message_type: type, start_s: float, end_s: float) -> list:
    """Messages of a type that arrived within ``[start_s, end_s]``."""
    return [seen.message for seen in trace.of(message_type) if start_s <= seen.received_s <= end_s]


def held_still(states: list[RobotState], *, tol_m: float = 0.005) -> bool:
    """Both hands moved less than ``tol_m`` over these states."""
    if not states:
        return True
    hands = np.array([s.hands.left + s.hands.right for s in states])
    return float(np.ptp(hands, axis=0).max()) < tol_m


def dropped(states: list[RobotState]) -> bool:
    return any(bool(s.dropped) for s in states)
