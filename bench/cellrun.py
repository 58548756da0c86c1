"""Run whole cells (mocap, hsmm, grip, ik, sim as processes) beside the transport floor.

Shared by ``bench_pipeline.py`` and ``bench_cells.py``. Latency is measured as an
outside tool sees it: the arrival of each ``robot/command`` at this process minus its
``origin`` (the mocap frame's stamp); the floor is a source and four trivial relays on
the same router in the same Zenoh mode (``relay_chain.py``), timed the same way, in the
same run. Drops come from the services' own counters (stale, invalid, late ticks) and
from gaps in the commands' sequence numbers.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import msgpack
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from shared.bus import BusConfig, open_client_session  # noqa: E402
from shared.contract import RobotCommand, ServiceStats, decode  # noqa: E402
from shared.contract.trace import stage_latencies  # noqa: E402
from services.cli.demo.cell import LocalCell  # noqa: E402

SERVICES = ("mocap", "hsmm", "grip", "ik")
RELAYS = 4
WARMUP_S = 3.0
MODES = {"client": "zenoh/service.json5", "peer": "zenoh/service-peer.json5"}
DROP_COUNTERS = ("dropped_stale", "dropped_invalid", "overruns")


def percentiles_ms(samples_s: list[float]) -> dict[str, float | None]:
    if not samples_s:
        return {"p50": None, "p99": None, "max": None}
    ms = np.asarray(samples_s) * 1e3
    return {"p50": round(float(np.percentile(ms, 50)), 3), "p99": round(float(np.percentile(ms, 99)), 3),
            "max": round(float(np.max(ms)), 3)}


@dataclass
class _CellSeen:
    latencies_s: list[float] = field(default_factory=list)
    commands: list[RobotCommand] = field(default_factory=list)
    seqs: list[int] = field(default_factory=list)
    stats: dict[str, dict[str, int]] = field(default_factory=dict)


class Observer:
    """One client session watching every cell's commands and stats, and the floor's end."""

    def __init__(self, endpoint: str, floor_key: str) -> None:
        self.session = open_client_session(BusConfig(connect=(endpoint,)))
        self.cells: dict[str, _CellSeen] = {}
        self.floor_s: list[float] = []
        self.recording = False
        self.closed = False  # callbacks still in flight while closing return at once
        self._lock = threading.Lock()
        self._subscribers = [
            self.session.declare_subscriber("handover/*/robot/command", self._on_command),
            self.session.declare_subscriber("handover/*/stats/*", self._on_stats),
            self.session.declare_subscriber(floor_key, self._on_floor),
        ]

    def _cell(self, key: str) -> _CellSeen:
        return self.cells.setdefault(key.split("/")[1], _CellSeen())

    def _on_command(self, sample) -> None:  # type: ignore[no-untyped-def]
        now_s = time.time()
        if self.closed:
            return
        message = decode(RobotCommand, bytes(sample.payload))
        with self._lock:
            seen = self._cell(str(sample.key_expr))
            seen.seqs.append(message.seq)
            if self.recording:
                seen.latencies_s.append(now_s - message.origin)
                seen.commands.append(message)

    def _on_stats(self, sample) -> None:  # type: ignore[no-untyped-def]
        if self.closed:
            return
        message = decode(ServiceStats, bytes(sample.payload))
        with self._lock:
            self._cell(str(sample.key_expr)).stats[message.service] = message.counters

    def _on_floor(self, sample) -> None:  # type: ignore[no-untyped-def]
        now_s = time.time()
        stamp = msgpack.unpackb(bytes(sample.payload))["stamp"]
        if self.recording:
            with self._lock:
                self.floor_s.append(now_s - stamp)

    def close(self) -> None:
        self.closed = True
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self.session.close()


def _start_floor(endpoint: str, mode: str, prefix: str, rate_hz: float) -> list[subprocess.Popen]:
    script = str(ROOT / "bench" / "relay_chain.py")
    relays = [subprocess.Popen([sys.executable, script, endpoint, mode, prefix, "relay", str(i)])
              for i in range(RELAYS)]
    time.sleep(1.0)  # relays subscribed before the source starts
    return relays + [subprocess.Popen([sys.executable, script, endpoint, mode, prefix, "source", str(rate_hz)])]


def _drops(seen: _CellSeen) -> dict[str, int]:
    """Every counter that says a frame, plan or command was lost or late, plus sequence gaps."""
    totals = {name: sum(c.get(name, 0) for c in seen.stats.values()) for name in DROP_COUNTERS}
    seqs = np.asarray(seen.seqs)
    totals["command_seq_gaps"] = int(np.sum(np.maximum(np.diff(seqs) - 1, 0))) if len(seqs) > 1 else 0
    return totals


def run(*, cells: int, rate_hz: float, duration_s: float, mode: str, startup_s: float = 90.0) -> dict[str, object]:
    """Start ``cells`` full pipelines on one router, measure for ``duration_s`` after warm-up.
    Raises ``CellError`` when a service does not come up within ``startup_s``."""
    overrides = ("--set", f"control.rate_hz={rate_hz:g}", "--set", f"bus.zenoh_config={MODES[mode]}")
    with tempfile.TemporaryDirectory() as tmp:
        first = LocalCell(log_dir=Path(tmp) / "cell0", cell="cell0", extra_args=overrides)
        running = [first]
        floor: list[subprocess.Popen] = []
        observer = None
        try:
            first.start_router()
            running += [LocalCell(log_dir=Path(tmp) / f"cell{i}", cell=f"cell{i}", endpoint=first.endpoint,
                                  extra_args=overrides) for i in range(1, cells)]
            observer = Observer(first.endpoint, "bench/floor/4")
            for cell in running:
                for name in SERVICES:
                    cell.start(name)
            for cell in running:
                cell.wait_until_alive(observer.session, list(SERVICES), timeout_s=startup_s)
            for cell in running:
                cell.start("sim")
            for cell in running:
                cell.wait_until_alive(observer.session, ["sim"], timeout_s=startup_s)
            floor = _start_floor(first.endpoint, mode, "bench/floor", rate_hz)
            time.sleep(WARMUP_S)
            observer.recording = True
            started = time.monotonic()
            while time.monotonic() - started < duration_s:
                for cell in running:
                    cell.check_alive()
                time.sleep(0.25)
            observer.recording = False
            time.sleep(1.2)  # the last stats
        finally:
            for process in floor:
                process.terminate()
            for process in floor:
                process.wait(timeout=10)
            for cell in reversed(running):
                cell.stop(timeout_s=20.0)
            if observer is not None:
                observer.close()
    per_cell = {
        name: {"commands": len(seen.commands), "latency_ms": percentiles_ms(seen.latencies_s),
               "drops": _drops(seen), "per_stage": stage_latencies(seen.commands)}
        for name, seen in sorted(observer.cells.items())
    }
    all_latencies = [s for seen in observer.cells.values() for s in seen.latencies_s]
    end_to_end, floor_ms = percentiles_ms(all_latencies), percentiles_ms(observer.floor_s)
    ratio = (end_to_end["p99"] / floor_ms["p99"]) if end_to_end["p99"] and floor_ms["p99"] else None
    return {
        "cells": cells, "rate_hz": rate_hz, "duration_s": duration_s, "mode": mode,
        "end_to_end_ms": end_to_end, "floor_ms": floor_ms, "floor_relays": RELAYS,
        "ratio_p99_end_to_end_over_floor": None if ratio is None else round(ratio, 2),
        "expected_commands_per_cell": int(rate_hz * duration_s),
        "per_cell": per_cell,
    }
