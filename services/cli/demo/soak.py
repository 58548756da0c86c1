"""A soak: a secured local cell hands objects over for a while, faults injected at random.

Faults, one every few seconds (seeded; every kind once in each run of four, in random
order): a service killed with SIGKILL and started
again, a service frozen (SIGSTOP) for a moment, a burst of garbage on every key from
every service identity, the router killed and started again. Recovery of a fault is
the time from its end (the service alive again, thawed, the router listening) to the
next robot command the observer sees; a restarted service's start-up (process start to
liveliness token: imports, models) is reported apart, as ``startup_s``. The result is a plain dict (JSON-ready):
what was injected, handovers ended and succeeded, drops, commands outside the joint
limits, recovery times. ``bench/bench_soak.py`` runs it for minutes, a test for one.
"""

from __future__ import annotations

import random
import time
from pathlib import Path

import numpy as np

from services.cli.demo.cell import LocalCell
from services.cli.demo.faults import PIPELINE, FaultyCell, commands_outside, first_after
from shared.bus import BusConfig, open_client_session
from shared.bus.secrets import credentials_file, ensure_secrets, identities
from shared.config import REPO_ROOT
from shared.contract import HandoverEnd, RobotCommand
from shared.monitoring.monitor import CellMonitor
from shared.robot import arm_joint_limits, bimanual_urdf

SERVICES = (*PIPELINE, "recorder")
FAULTS = ("kill", "stall", "garbage", "router")
RECOVERY_WAIT_S = 20.0


def run_soak(duration_s: float, out: Path, *, seed: int = 0, gap_s: tuple[float, float] = (4.0, 8.0)) -> dict:
    """Run the cell for ``duration_s`` with faults; returns the results (see the module doc)."""
    rng = random.Random(seed)
    secrets = out / "secrets"
    ensure_secrets(secrets, identities(REPO_ROOT / "config" / "zenoh" / "router-secured.json5"))
    cell = FaultyCell(LocalCell(log_dir=out / "logs", secrets_dir=secrets), args={
        "recorder": ["--out", str(out / "soak.mcap")], "mocap": ["--seed", str(seed)]})
    cell.cell.start_router()
    session = open_client_session(BusConfig(cell=cell.cell.cell, connect=(cell.cell.endpoint,),
                                            credentials=str(credentials_file(secrets, "observer"))))
    monitor = CellMonitor(session, cell.cell.cell)
    faults: list[dict] = []
    try:
        for name in ("recorder", "mocap", "hsmm", "grip", "ik"):
            cell.start(name)
        cell.cell.wait_until_alive(session, ["recorder", "mocap", "hsmm", "grip", "ik"])
        cell.start("sim")
        cell.cell.wait_until_alive(session, ["sim"])
        started_s = time.time()
        deadline = time.monotonic() + duration_s
        kinds: list[str] = []
        while time.monotonic() + gap_s[1] + RECOVERY_WAIT_S < deadline:
            time.sleep(rng.uniform(*gap_s))
            if not kinds:
                kinds = rng.sample(FAULTS, len(FAULTS))
            faults.append(_inject(cell, session, monitor, rng, kinds.pop()))
        time.sleep(max(0.0, deadline - time.monotonic()))
        alive = {name for name in SERVICES if cell.cell.processes.get(name) is not None
                 and cell.cell.processes[name].poll() is None}
    finally:
        monitor.close()
        session.close()
        cell.cell.stop()
    limits = arm_joint_limits(bimanual_urdf())
    ends = [s.message.detail for s in monitor.trace.of(HandoverEnd)]
    recoveries = [f["recovery_s"] for f in faults if f["recovery_s"] is not None]
    return {
        "duration_s": round(time.time() - started_s, 1),
        "seed": seed,
        "faults_injected": len(faults),
        "faults_by_kind": {kind: sum(1 for f in faults if f["kind"] == kind) for kind in FAULTS},
        "faults_not_recovered": sum(1 for f in faults if f["recovery_s"] is None),
        "handovers_ended": len(ends),
        "handovers_succeeded": sum(1 for e in ends if e.succeeded),
        "dropped": sum(1 for e in ends if e.dropped),
        "commands": len(monitor.trace.of(RobotCommand)),
        "commands_outside_limits": commands_outside(monitor.trace, limits.lower, limits.upper),
        "recovery_s": {"p50": _round(np.median(recoveries)) if recoveries else None,
                       "max": _round(max(recoveries)) if recoveries else None},
        "restart_startup_max_s": {name: max(f["startup_s"] for f in faults if f["target"] == name and f["startup_s"])
                                  for name in sorted({f["target"] for f in faults if f["startup_s"]})},
        "services_alive_at_end": sorted(alive),
        "faults": faults,
    }


def _inject(cell: FaultyCell, session, monitor: CellMonitor, rng: random.Random, kind: str) -> dict:
    target = rng.choice(SERVICES) if kind in ("kill", "stall") else None
    started_s = time.time()
    startup_s = None
    if kind == "kill":
        cell.kill(target)
        time.sleep(rng.uniform(0.5, 2.0))
        spawned_s = time.time()
        cell.start(target)
        cell.cell.wait_until_alive(session, [target], timeout_s=60)
        startup_s = round(time.time() - spawned_s, 3)
    elif kind == "stall":
        cell.stall(target, rng.uniform(0.5, 2.0))
    elif kind == "garbage":
        _garbage_from_every_identity(cell, rng.uniform(0.5, 1.5))
    else:
        cell.restart_router(down_s=rng.uniform(0.5, 1.5))
        cell.cell.wait_until_alive(session, list(SERVICES), timeout_s=60)
    ended_s = time.time()
    deadline = time.monotonic() + RECOVERY_WAIT_S
    while (command_s := first_after(monitor.trace, RobotCommand, ended_s)) is None and time.monotonic() < deadline:
        time.sleep(0.05)
    return {"kind": kind, "target": target, "at_s": round(started_s, 3), "lasted_s": round(ended_s - started_s, 3),
            "recovery_s": None if command_s is None else round(command_s - ended_s, 3),
            "startup_s": startup_s}


def _garbage_from_every_identity(cell: FaultyCell, seconds: float) -> None:
    """Each service identity (so what its access allows reaches the others) sends garbage."""
    sessions = [open_client_session(BusConfig(cell=cell.cell.cell, connect=(cell.cell.endpoint,),
                                              credentials=str(credentials_file(cell.cell.secrets_dir, name))))
                for name in PIPELINE]
    try:
        for session in sessions:
            cell.garbage(session, seconds / len(sessions))
    finally:
        for session in sessions:
            session.close()


def _round(value: float) -> float:
    return round(float(value), 3)
