"""Start-up: time from a service's process launch to its liveliness token on the router.

One router on loopback; for each service and repetition a fresh process
(``python -m services.<name>``, default configuration, its own cell so no earlier
token is seen) is launched, and the time from ``Popen`` to the token's arrival at an
observer session (a liveliness subscriber on the same router) is taken; then it is
stopped. Beside the services, the floor: an interpreter that only imports zenoh,
opens a session in the same mode and declares a token. One extra launch per service
with ``-X importtime`` says how much of the time is imports (top-level cumulative).
Writes bench/results/startup.json.
Usage: python bench/bench_startup.py [--repeat 5] [--services grip ik hsmm mocap sim baseline]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import zenoh

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from common import load_average, write_results  # noqa: E402
from shared.bus import BusConfig, open_client_session  # noqa: E402
from shared.contract import alive_key  # noqa: E402
from services.cli.demo.cell import LocalCell  # noqa: E402

TARGET_S = 1.5
TIMEOUT_S = 60.0
FLOOR = (
    "import sys, zenoh\n"
    "from shared.bus import BusConfig, open_client_session\n"
    "from shared.contract import alive_key\n"
    "session = open_client_session(BusConfig(connect=(sys.argv[1],), zenoh_config='zenoh/service-peer.json5'))\n"
    "token = session.liveliness().declare_token(alive_key(sys.argv[2], 'floor'))\n"
    "sys.stdin.read()\n"
)
"""The least a Python service process does before its token: interpreter, zenoh, one peer session."""


def _command(service: str, endpoint: str, cell: str) -> list[str]:
    if service == "floor":
        return [sys.executable, "-c", FLOOR, endpoint, cell]
    return [sys.executable, "-m", f"services.{service}", "--connect", endpoint, "--cell", cell]


def launch_to_token_s(session: zenoh.Session, service: str, endpoint: str, cell: str, log: Path,
                      extra_python: tuple[str, ...] = ()) -> float:
    """Launch one process, return seconds until its token reaches ``session``; stop it."""
    arrived = threading.Event()
    subscriber = session.liveliness().declare_subscriber(
        alive_key(cell, service), lambda sample: arrived.set() if sample.kind == zenoh.SampleKind.PUT else None
    )
    command = _command(service, endpoint, cell)
    command[1:1] = extra_python
    with log.open("w") as out:
        started = time.monotonic()
        process = subprocess.Popen(command, cwd=ROOT, stdin=subprocess.PIPE, stdout=out, stderr=subprocess.STDOUT)
        try:
            while not arrived.wait(0.01):
                if process.poll() is not None:
                    raise RuntimeError(f"{service} exited with {process.returncode}: {log.read_text()[-2000:]}")
                if time.monotonic() - started > TIMEOUT_S:
                    raise RuntimeError(f"{service}: no liveliness token within {TIMEOUT_S:.0f} s")
            elapsed = time.monotonic() - started
        finally:
            process.terminate()
            process.stdin.close()  # the floor waits on stdin
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            subscriber.undeclare()
    return elapsed


def import_seconds(importtime_log: str) -> tuple[float, list[tuple[str, float]]]:
    """Total of the top-level cumulative import times in a ``-X importtime`` log, and the
    five largest top-level imports (a nested import is inside its parent's cumulative)."""
    top: list[tuple[str, float]] = []
    for line in importtime_log.splitlines():
        match = re.match(r"import time:\s+\d+ \|\s+(\d+) \|( *)(\S+)", line)
        if match and len(match.group(2)) == 1:  # one space of indent: imported by no other module
            top.append((match.group(3), int(match.group(1)) / 1e6))
    return sum(s for _, s in top), sorted(top, key=lambda item: -item[1])[:5]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--services", nargs="+", default=["grip", "ik", "hsmm", "mocap", "sim", "baseline", "chain"])
    args = parser.parse_args()
    rows: dict[str, dict[str, object]] = {}
    load_before = load_average()
    with tempfile.TemporaryDirectory() as tmp:
        cell = LocalCell(log_dir=Path(tmp), cell="startup")
        cell.start_router()
        session = open_client_session(BusConfig(connect=(cell.endpoint,)))
        try:
            for service in ["floor", *args.services]:
                times = [launch_to_token_s(session, service, cell.endpoint, f"startup{i}", Path(tmp) / f"{service}{i}.log")
                         for i in range(args.repeat)]
                log = Path(tmp) / f"{service}-importtime.log"
                launch_to_token_s(session, service, cell.endpoint, "importtime", log, ("-X", "importtime"))
                imports_s, largest = import_seconds(log.read_text(errors="replace"))
                ms = np.asarray(times) * 1e3
                rows[service] = {
                    "launch_to_token_ms": {"p50": round(float(np.median(ms)), 1), "max": round(float(ms.max()), 1),
                                           "all": [round(float(t), 1) for t in ms]},
                    "meets_target": bool(ms.max() <= TARGET_S * 1e3) if service != "floor" else None,
                    "imports_ms_with_importtime": round(imports_s * 1e3, 1),
                    "largest_top_level_imports_ms": {name: round(s * 1e3, 1) for name, s in largest},
                }
                print(service, rows[service]["launch_to_token_ms"], flush=True)
        finally:
            session.close()
            cell.stop()
    results = {
        "load_average": {"before": load_before, "after": load_average()},
        "target_ms": TARGET_S * 1e3, "repeat": args.repeat, "zenoh_config": "zenoh/service-peer.json5 (default)",
        "services": rows,
    }
    write_results("startup", results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
