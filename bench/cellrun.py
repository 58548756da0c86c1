"""Run whole cells (mocap, hsmm, grip, ik, sim as processes) and the transport floor.

Shared by ``bench_pipeline.py`` and ``bench_cells.py``. Latency is measured as an
outside tool sees it: the arrival of each ``robot/command`` at this process minus its
``origin`` (the mocap frame's stamp); the floor is a source and four trivial relays on
the same router in the same Zenoh mode (``relay_chain.py``), timed the same way, in the
same run: beside the cells, or alone on the routers just before them.

Loss is proved two ways. End to end: every ``mocap/receiver`` frame stamped inside the
measured window is looked up among the commands' ``origin``s (a frame with no command
was lost somewhere), and the frames seen are compared with ``rate x duration`` (a
shortfall is ticks the source skipped). Per stage: each service's ``stats/*`` counters
are differenced between the window's start and end, and every counter that means an
input was lost or a tick was skipped is summed (``DROP_COUNTERS``); the counters that mean
"nothing to do by design at a handover boundary" are reported apart (``BOUNDARY_COUNTERS``).
Each process's CPU time over the window says where the cores went; ``profile`` samples
some of cell0's services with py-spy for the whole window, while they hold the GIL (where
their CPU goes, not their waiting).

``chain`` runs hsmm, grip and ik in one process (``services.chain``) instead of three; the
rest, the floor and the accounting stay as they are (each hosted stage still publishes its
own ``stats/*``).

``mesh`` runs the lab topology instead (docs/topology.md): two routers linked to each
other stand for two hosts, the mocap PC (router, mocap, hsmm, and the observer, as a
tool there would be) and the robot PC (its router, grip, ik, sim). The floor is split
the same way, its source and first relay on the mocap PC and the other three relays on
the robot PC, so both chains cross between the routers twice.
"""

from __future__ import annotations

import contextlib
import gc
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from collections import Counter
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import msgpack
import numpy as np
import zenoh

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from shared.bus import BusConfig, open_client_session  # noqa: E402
from shared.bus.session import use_zenoh_runtime  # noqa: E402
from shared.config import load_config  # noqa: E402
from shared.contract import HandoverEnd, RobotCommand, ServiceStats, decode  # noqa: E402
from shared.contract.trace import stage_latencies  # noqa: E402
from services.cli.demo.cell import LocalCell  # noqa: E402

SERVICES = ("mocap", "hsmm", "grip", "ik")
CHAINED = ("hsmm", "grip", "ik")
"""With ``chain``: the stages ``services.chain`` runs in one process."""
ROBOT_HOST = ("grip", "ik", "sim")
"""With ``mesh``: the services behind the second router, the robot PC's."""
FLOOR_ON_ROBOT_HOST = (1, 2, 3)
"""With ``mesh``: the relays behind the second router, so the floor crosses like the pipeline."""
RELAYS = 4
FLOOR_PREFIX = "bench/floor"
FLOOR_BESIDE, FLOOR_APART = "beside", "apart"
"""Where ``run`` measures the floor: beside the cells, or alone before them on the same routers."""
WARMUP_S = 3.0
SETTLE_S = 0.5  # commands of the window's last frames still arrive after it
MODES = {"client": "zenoh/service.json5", "peer": "zenoh/service-peer.json5"}
FRAMES_QUEUED = 1 << 18
"""Frames the observer's channel holds between drains: minutes of 1 kHz, so it never fills
(a full channel would hold up the observer's Zenoh)."""
DROP_COUNTERS = ("dropped_stale", "dropped_invalid", "overruns", "held_stale_state", "stale_frames", "no_frame",
                 "no_prediction")
"""An input thrown away (stale, invalid, inbox full), a tick skipped (a source too far behind the
clock to catch up), or no output for a frame. A tick run late to catch up (``late_ticks``) loses
nothing: it is reported apart."""
BOUNDARY_COUNTERS = ("waiting_for_state", "from_previous_handover")
"""By design at a handover start: inputs of the previous handover, and frames before the new one's first state."""
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
PY_SPY = Path(sys.executable).parent / "py-spy"  # optional: not a project dependency
_FRAME = re.compile(r"^(.*) \((.*?)(?::\d+)?\)$")  # py-spy: "function (path/file.py:line)"


@contextlib.contextmanager
def collector_paused() -> Iterator[None]:
    """No cycle collection in this process while it times arrivals. Why: a full collection
    of what the observer holds took up to 68 ms at 1 kHz (measured with ``gc.callbacks``),
    holding the GIL, so the commands that arrived meanwhile were timed late: the observer's
    pause counted as the pipeline's latency (it was that run's maximum). Its setup is
    frozen, not scanned again; what the window allocates is collected after it."""
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.enable()
        gc.unfreeze()


def percentiles_ms(samples_s: list[float]) -> dict[str, float | None]:
    if not samples_s:
        return {"p50": None, "p99": None, "max": None}
    ms = np.asarray(samples_s) * 1e3
    return {"p50": round(float(np.percentile(ms, 50)), 3), "p99": round(float(np.percentile(ms, 99)), 3),
            "max": round(float(np.max(ms)), 3)}


@dataclass
class _CellSeen:
    frame_stamps: list[float] = field(default_factory=list)
    commands: list[tuple[float, RobotCommand]] = field(default_factory=list)  # (arrival, message)
    outcomes: Counter[str] = field(default_factory=Counter)  # handovers ended in the window, by outcome
    stats: dict[str, dict[str, int]] = field(default_factory=dict)


class Observer:
    """One session watching every cell's frames, commands and stats, and the floor's end, in
    the cells' Zenoh mode: in peer mode the stages send to it directly, as to each other, and
    the router forwards nothing of the measured traffic.

    Frames wait in a Zenoh channel until :meth:`drain_frames`, not a Python callback each: a
    frame's stamp does not depend on when it is read (a command's arrival does, so commands
    keep their callback), and at 1 kHz a callback per frame took a few % of a core from the
    cells measured."""

    def __init__(self, endpoint: str, floor_key: str, zenoh_config: str = MODES["client"]) -> None:
        self.session = open_client_session(BusConfig(connect=(endpoint,), zenoh_config=zenoh_config))
        self.cells: dict[str, _CellSeen] = {}
        self.floor_s: list[float] = []
        self.recording = False
        self.closed = False  # callbacks still in flight while closing return at once
        self._lock = threading.Lock()
        self._frames = self.session.declare_subscriber("handover/*/mocap/receiver",
                                                       zenoh.handlers.FifoChannel(FRAMES_QUEUED))
        self._subscribers = [
            self._frames,
            self.session.declare_subscriber("handover/*/robot/command", self._on_command),
            self.session.declare_subscriber("handover/*/stats/*", self._on_stats),
            self.session.declare_subscriber(f"handover/*/{HandoverEnd.TOPIC}", self._on_handover_end),
            self.session.declare_subscriber(floor_key, self._on_floor),
        ]

    def _cell(self, key: str) -> _CellSeen:
        return self.cells.setdefault(key.split("/")[1], _CellSeen())

    def drain_frames(self) -> None:
        """Take the stamps of the frames queued since the last drain (only the stamp: cheap)."""
        while (sample := self._frames.try_recv()) is not None:
            stamp = msgpack.unpackb(bytes(sample.payload))["stamp"]
            with self._lock:
                self._cell(str(sample.key_expr)).frame_stamps.append(stamp)

    def _on_command(self, sample) -> None:  # type: ignore[no-untyped-def]
        now_s = time.time()
        if self.recording and not self.closed:
            message = decode(RobotCommand, bytes(sample.payload))
            with self._lock:
                self._cell(str(sample.key_expr)).commands.append((now_s, message))

    def _on_stats(self, sample) -> None:  # type: ignore[no-untyped-def]
        if self.closed:
            return
        message = decode(ServiceStats, bytes(sample.payload))
        with self._lock:
            self._cell(str(sample.key_expr)).stats[message.service] = message.counters

    def _on_handover_end(self, sample) -> None:  # type: ignore[no-untyped-def]
        if self.recording and not self.closed:
            message = decode(HandoverEnd, bytes(sample.payload))
            with self._lock:
                self._cell(str(sample.key_expr)).outcomes[message.detail.outcome] += 1

    def _on_floor(self, sample) -> None:  # type: ignore[no-untyped-def]
        now_s = time.time()
        if self.recording:
            stamp = msgpack.unpackb(bytes(sample.payload))["stamp"]
            with self._lock:
                self.floor_s.append(now_s - stamp)

    def stats_snapshot(self) -> dict[str, dict[str, dict[str, int]]]:
        with self._lock:
            return {cell: {service: dict(c) for service, c in seen.stats.items()} for cell, seen in self.cells.items()}

    def close(self) -> None:
        self.closed = True
        for subscriber in self._subscribers:
            subscriber.undeclare()
        self.session.close()


def _start_floor(endpoint: str, mode: str, rate_hz: float, robot_host: str | None = None) -> list[subprocess.Popen]:
    """The relays and their source on ``endpoint``; with ``robot_host`` (the second router of
    ``mesh``) the relays of ``FLOOR_ON_ROBOT_HOST`` on that one."""
    script = str(ROOT / "bench" / "relay_chain.py")
    at = lambda i: robot_host if robot_host is not None and i in FLOOR_ON_ROBOT_HOST else endpoint  # noqa: E731
    env = _floor_env()
    relays = [subprocess.Popen([sys.executable, script, at(i), mode, FLOOR_PREFIX, "relay", str(i)], env=env)
              for i in range(RELAYS)]
    time.sleep(1.0)  # relays subscribed before the source starts
    return relays + [subprocess.Popen([sys.executable, script, endpoint, mode, FLOOR_PREFIX, "source", str(rate_hz)],
                                      env=env)]


def _stop_floor(relays: list[subprocess.Popen]) -> None:
    for process in relays:
        process.terminate()
    for process in relays:
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:  # a relay starved by a saturated machine: it must not outlive the run
            process.kill()
            process.wait()


def _measure_floor_alone(observer: Observer, endpoint: str, mode: str, rate_hz: float, robot_host: str | None,
                         duration_s: float) -> None:
    """The floor on the routers with no cell running, timed into ``observer.floor_s``: at
    an absolute target (1 kHz, several cells) its processes would otherwise take cores
    from the cells it is a measure for (at 1 kHz, about 40 % of one of the two)."""
    relays = _start_floor(endpoint, mode, rate_hz, robot_host)
    try:
        time.sleep(WARMUP_S)
        observer.recording = True
        time.sleep(duration_s)
        observer.recording = False
    finally:
        _stop_floor(relays)


def _floor_env() -> dict[str, str]:
    """The floor's processes run on the Zenoh threads the services run on (``bus.zenoh_runtime``),
    so the ratio compares the stages' cost, not two runtime layouts."""
    env = dict(os.environ)
    use_zenoh_runtime(BusConfig.from_tree(load_config()).zenoh_runtime, env)
    return env


def machine_ticks() -> tuple[int, int]:
    """(stolen, all) CPU ticks of the machine so far (/proc/stat): on a virtual machine the
    hypervisor's share (steal) is time no process here got, whatever the load average says."""
    ticks = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return ticks[7], sum(ticks[:8])  # user nice system idle iowait irq softirq steal


def steal_percent(before: tuple[int, int], after: tuple[int, int]) -> float:
    """Share of the machine's CPU time the hypervisor took between two ``machine_ticks``."""
    total = after[1] - before[1]
    return round(100.0 * (after[0] - before[0]) / total, 1) if total > 0 else 0.0


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (/proc/PID/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


def _counter_delta(before: dict[str, dict[str, int]], after: dict[str, dict[str, int]]) -> dict[str, dict[str, int]]:
    return {service: {name: value - before.get(service, {}).get(name, 0) for name, value in counters.items()
                      if value - before.get(service, {}).get(name, 0)}
            for service, counters in sorted(after.items())}


def _accounting(seen: _CellSeen, window: tuple[float, float], rate_hz: float, duration_s: float,
                counters: dict[str, dict[str, int]]) -> dict[str, object]:
    """Frames, commands and every loss counter of one cell over the measured window."""
    start_s, end_s = window
    frames = [s for s in seen.frame_stamps if start_s <= s <= end_s]
    in_window = [(arrival, c) for arrival, c in seen.commands if start_s <= c.origin <= end_s]
    origins = {c.origin for _, c in in_window}
    seqs = np.asarray(sorted(c.seq for _, c in in_window))
    return {
        "frames_expected": int(round(rate_hz * duration_s)),
        "handovers_ended": dict(sorted(seen.outcomes.items())),
        "frames_seen": len(frames),
        "frames_without_command": sum(1 for s in frames if s not in origins),
        "commands": len(in_window),
        "command_seq_gaps": int(np.sum(np.maximum(np.diff(seqs) - 1, 0))) if len(seqs) > 1 else 0,
        "latency_ms": percentiles_ms([arrival - c.origin for arrival, c in in_window]),
        "drops": {name: sum(c.get(name, 0) for c in counters.values()) for name in DROP_COUNTERS},
        "boundary": {name: sum(c.get(name, 0) for c in counters.values()) for name in BOUNDARY_COUNTERS},
        "late_ticks": sum(c.get("late_ticks", 0) for c in counters.values()),
        "counters": counters,
        "per_stage": stage_latencies(c for _, c in in_window),
    }


def _profile(pid: int, duration_s: float, out: Path) -> subprocess.Popen:
    """py-spy sampling ``pid`` without pausing it, only while one of its threads holds the
    GIL (``--gil``: its Python CPU; without it, most samples are a stage waiting for input),
    raw collapsed stacks into ``out``."""
    return subprocess.Popen([str(PY_SPY), "record", "--pid", str(pid), "--duration", str(int(duration_s)),
                             "--rate", "250", "--nonblocking", "--gil", "--format", "raw", "--output", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def summarise_profile(collapsed: str, top: int = 12) -> dict[str, object]:
    """Share of samples per function: self (the leaf) and inclusive (anywhere in the stack)."""
    own: Counter[str] = Counter()
    inclusive: Counter[str] = Counter()
    total = 0
    for line in collapsed.splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack or not count.isdigit():
            continue
        frames = [_FRAME.sub(lambda m: f"{m[1]} ({Path(m[2]).name})", f) for f in stack.split(";")]
        total += int(count)
        own[frames[-1]] += int(count)
        for name in set(frames):
            inclusive[name] += int(count)
    share = lambda c: {name: round(n / total, 3) for name, n in c.most_common(top)}  # noqa: E731
    return {"samples": total, "self": share(own) if total else {}, "inclusive": share(inclusive) if total else {}}


def _process_of(service: str, chain: bool, mocap_in_sim: bool) -> str:
    """The process that runs ``service`` in a cell of that layout."""
    if chain and service in CHAINED:
        return "chain"
    return "sim" if mocap_in_sim and service == "mocap" else service


def run(*, cells: int, rate_hz: float, duration_s: float, mode: str, startup_s: float = 90.0,
        floor: str | None = FLOOR_BESIDE, profile: Sequence[str] = (), mesh: bool = False, chain: bool = False,
        mocap_in_sim: bool = False) -> dict[str, object]:
    """Start ``cells`` full pipelines on one router (``mesh``: one cell split over two linked
    routers; ``chain``: each cell's stages in one process; ``mocap_in_sim``: each cell's
    synthetic person in its simulator's process, ``sim --with-mocap``), measure for
    ``duration_s`` after warm-up. ``floor``: the transport floor beside the cells
    (``FLOOR_BESIDE``), alone on the same routers for ``duration_s`` before the cells start
    (``FLOOR_APART``), or not at all (None). Raises ``CellError`` when a service does not
    come up within ``startup_s``."""
    if floor not in (FLOOR_BESIDE, FLOOR_APART, None):
        raise ValueError(f"floor={floor!r}: {FLOOR_BESIDE!r}, {FLOOR_APART!r} or None")
    if mesh and cells != 1:
        raise ValueError("the mesh topology runs one cell")
    if mesh and (chain or mocap_in_sim):
        raise ValueError("the mesh topology splits the services over two hosts, one process each")
    own_process = [name for name in SERVICES if not (mocap_in_sim and name == "mocap")]
    overrides = ("--set", f"control.rate_hz={rate_hz:g}", "--set", f"bus.zenoh_config={MODES[mode]}")
    with tempfile.TemporaryDirectory() as tmp:
        first = LocalCell(log_dir=Path(tmp) / "cell0", cell="cell0", extra_args=overrides)
        pipelines = [first]  # one LocalCell per cell, on the first router
        robot_host = LocalCell(log_dir=Path(tmp) / "robot-host", cell="cell0", extra_args=overrides) if mesh else None
        running = pipelines + ([] if robot_host is None else [robot_host])  # whatever holds processes
        host_of = lambda cell, name: robot_host if robot_host is not None and name in ROBOT_HOST else cell  # noqa: E731
        relays: list[subprocess.Popen] = []
        observer = None
        profilers: dict[str, subprocess.Popen] = {}
        try:
            first.start_router()
            if robot_host is not None:
                robot_host.start_router(mesh=(first.endpoint,))
            others = [LocalCell(log_dir=Path(tmp) / f"cell{i}", cell=f"cell{i}", endpoint=first.endpoint,
                                extra_args=overrides) for i in range(1, cells)]
            pipelines += others
            running += others
            observer = Observer(first.endpoint, f"{FLOOR_PREFIX}/{RELAYS}", MODES[mode])
            floor_at = (first.endpoint, mode, rate_hz, None if robot_host is None else robot_host.endpoint)
            if floor == FLOOR_APART:
                _measure_floor_alone(observer, *floor_at, duration_s=duration_s)
            for cell in pipelines:
                for name in own_process:
                    if not (chain and name in CHAINED):
                        host_of(cell, name).start(name)
                if chain:
                    cell.start("chain", "--stages", ",".join(CHAINED))
            for cell in pipelines:
                cell.wait_until_alive(observer.session, own_process, timeout_s=startup_s)
            for cell in pipelines:
                host_of(cell, "sim").start("sim", *(["--with-mocap"] if mocap_in_sim else []))
            for cell in pipelines:
                cell.wait_until_alive(observer.session, ["sim"] + (["mocap"] if mocap_in_sim else []),
                                      timeout_s=startup_s)
            if floor == FLOOR_BESIDE:
                relays = _start_floor(*floor_at)
            time.sleep(WARMUP_S)
            processes = {f"{cell.cell}/{name}": p for cell in running for name, p in cell.processes.items()
                         if cell is not robot_host or name != "router"}
            if robot_host is not None:
                processes["cell0/robot_host_router"] = robot_host.processes["router"]
            processes |= {f"floor/{i}": p for i, p in enumerate(relays)}
            cpu_before = {name: cpu_seconds(p.pid) for name, p in processes.items()}
            cpu_before["observer"] = time.process_time()
            ticks_before = machine_ticks()
            stats_before = observer.stats_snapshot()
            sampled = list(dict.fromkeys(_process_of(name, chain, mocap_in_sim) for name in profile))
            if PY_SPY.exists():
                profilers = {name: _profile(processes[f"cell0/{name}"].pid, duration_s, Path(tmp) / f"{name}.profile")
                             for name in sampled}
            with collector_paused():
                observer.recording = True
                window_start_s, started = time.time(), time.monotonic()
                load_during = []
                while time.monotonic() - started < duration_s:
                    for cell in running:
                        cell.check_alive()
                    observer.drain_frames()
                    time.sleep(0.25)
                    if len(load_during) < (time.monotonic() - started) // 5:
                        load_during.append(round(os.getloadavg()[0], 2))
                window_end_s, elapsed_s = time.time(), time.monotonic() - started
                cpu = {name: cpu_seconds(p.pid) - cpu_before[name] for name, p in processes.items()}
                cpu["observer"] = time.process_time() - cpu_before["observer"]
                steal = steal_percent(ticks_before, machine_ticks())
                time.sleep(SETTLE_S)
                observer.recording = False
                observer.drain_frames()
            time.sleep(1.2)  # the last stats
            stats_after = observer.stats_snapshot()
            profiled = {}
            for name, profiler in profilers.items():
                profiler.wait(timeout=60)
                profiled[name] = summarise_profile((Path(tmp) / f"{name}.profile").read_text(errors="replace"))
        finally:
            _stop_floor(relays)
            for profiler in profilers.values():
                if profiler.poll() is None:
                    profiler.kill()
            for cell in reversed(running):
                cell.stop(timeout_s=20.0)
            if observer is not None:
                observer.close()
    window = (window_start_s, window_end_s)
    per_cell = {name: _accounting(seen, window, rate_hz, duration_s,
                                  _counter_delta(stats_before.get(name, {}), stats_after.get(name, {})))
                for name, seen in sorted(observer.cells.items())}
    latencies = [arrival - c.origin for seen in observer.cells.values() for arrival, c in seen.commands
                 if window_start_s <= c.origin <= window_end_s]
    end_to_end, floor_ms = percentiles_ms(latencies), percentiles_ms(observer.floor_s)
    ratio = (end_to_end["p99"] / floor_ms["p99"]) if end_to_end["p99"] and floor_ms["p99"] else None
    result: dict[str, object] = {
        "cells": cells, "rate_hz": rate_hz, "duration_s": duration_s, "mode": mode,
        "topology": "mesh" if mesh else "one router",
        "stage_processes": "chain" if chain else "one per stage",
        "mocap_process": "sim" if mocap_in_sim else "own",
        "load_average_during": load_during,
        "steal_percent_during": steal,
        "end_to_end_ms": end_to_end, "floor_ms": floor_ms if floor else None, "floor_relays": RELAYS if floor else 0,
        "floor_run": floor,
        "ratio_p99_end_to_end_over_floor": None if ratio is None else round(ratio, 2),
        "cpu_percent_of_one_core": {name: round(100 * s / elapsed_s, 1) for name, s in sorted(cpu.items())},
        "per_cell": per_cell,
    }
    if profile:
        result["profiles"] = {f"cell0/{name}": {"py_spy_rate_hz": 250, "gil_only": True, **profiled[name]}
                              if profilers else {"missing": f"{PY_SPY} (pip install py-spy)"} for name in sampled}
    return result
