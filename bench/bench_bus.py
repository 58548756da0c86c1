"""Receiving on the bus: CPU and latency per message of a service's inbox, beside Zenoh's own cost.

Every pipeline service takes its inputs the same way: a Zenoh callback decodes and
validates each sample into the node's inbox, and the service loop takes it from there
(``shared.bus.node``). On 2 cores shared by eight processes that hand-off is paid about
fifteen times per mocap frame, so its CPU is the cell's as much as any stage's.

A source (this process, a ``Node`` publisher) sends ``mocap/receiver`` at ``--rate`` Hz
through a loopback router; a receiver process takes every message, as one of:
- ``zenoh``: a plain subscriber callback that unpacks the msgpack map and reads its stamp
  (the floor: what Zenoh and msgpack cost, as the relays of ``relay_chain.py``);
- ``node``: a ``Node`` subscription whose service loop takes each validated message from
  the inbox (``node.messages()``), as every service does;
- ``stage``: the same with the stale-input watchdog on that input, as every pipeline stage
  runs its sensed inputs (``services/stage_loop.py``). The watchdog is told of arrivals by
  the node's callback; it used to declare a subscriber of its own, which on this machine
  cost a stage ~0.1 ms of CPU per message (a second callback and decode).
each in both of the services' Zenoh modes (``MODES``: peer, the default, and client; the
source and the receiver both in it, through the same router). The cases alternate,
``--repeat`` runs each, in one run of this script. Per run: the receiver's CPU time (all
its threads) over the window per message, and the latency from the message's stamp to
the moment the callback (zenoh) or the service loop (node) has it. Everything else is the
project's bus configuration (``config/handover.yaml``: inbox, stale age, Zenoh's threads).
Beside them, in peer mode, the zenoh and node receivers once more on Zenoh's default six
threads (``ZENOH_RUNTIME`` in the receiver's environment) instead of ``bus.zenoh_runtime``:
what the choice of threads costs per message. And the zenoh receiver once more with the
source's payloads in shared memory (``SharedMemoryPut``: Zenoh hands a payload over in
shared memory only when the publisher allocated it from a shared-memory provider; its
transport has shared memory on by default): the receiver counts how many arrived that way,
and every run records the source's CPU per ``put`` on its own thread.
Writes bench/results/bus.json. Usage: python bench/bench_bus.py [--rate 240] [--seconds 8] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import msgpack
import numpy as np
import zenoh

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from shared.bus import BusConfig, Node, Publisher, open_client_session  # noqa: E402
from shared.bus.watchdog import InputWatchdog, SafetyConfig  # noqa: E402
from shared.config import load_config  # noqa: E402
from shared.contract import ReceiverHands, topic_key  # noqa: E402
from services.cli.demo.cell import LocalCell  # noqa: E402
from common import load_average, write_results  # noqa: E402

VARIANTS = ("zenoh", "node", "stage")
MODES = {"peer": "zenoh/service-peer.json5", "client": "zenoh/service.json5"}
ZENOH_DEFAULT_THREADS = "(rx: (worker_threads: 2))"
"""A ``ZENOH_RUNTIME`` that keeps Zenoh's own thread layout (what ``zenoh-default`` leaves
alone); set in the environment it takes precedence over ``bus.zenoh_runtime``."""
COMPARED_VARIANTS = ("zenoh", "node")
SHARED_MEMORY_BYTES = 1 << 20  # the source's provider: a few thousand messages in flight
CELL = "busbench"
WARMUP_MESSAGES = 100  # the receiver's window opens after these (sessions and routes settled)


def bus_config(endpoint: str, mode: str) -> BusConfig:
    """The services' own bus settings in Zenoh mode ``mode``, on the bench's router and cell."""
    tree = load_config()
    tree["bus"] = {**(tree.get("bus") or {}), "connect": [endpoint], "cell": CELL, "zenoh_config": MODES[mode]}
    return BusConfig.from_tree(tree)


class SharedMemoryPut:
    """A Zenoh publisher whose ``put`` copies each payload into a buffer of a shared-memory
    provider first: how a publisher asks Zenoh to hand the payload over in shared memory
    (the only way it does). Stands in for the ``zenoh.Publisher`` a ``Publisher`` wraps."""

    def __init__(self, publisher: zenoh.Publisher) -> None:
        self._publisher = publisher
        self._provider = zenoh.shm.ShmProvider.default_backend(SHARED_MEMORY_BYTES)
        # wait for a buffer the receivers have let go of, collecting freed ones, rather than fail
        self._policy = zenoh.shm.BlockOn(zenoh.shm.GarbageCollect())

    def put(self, payload: bytes) -> None:
        buffer = self._provider.alloc(len(payload), policy=self._policy)
        buffer[0:len(payload)] = payload
        self._publisher.put(zenoh.ZBytes(buffer))

    def undeclare(self) -> None:
        self._publisher.undeclare()


def receive(variant: str, mode: str, endpoint: str, seconds: float) -> dict[str, float]:
    """Receiver process: take messages for ``seconds`` after the warm-up; CPU and latency
    (and for the zenoh variant, how many came in shared memory)."""
    config = bus_config(endpoint, mode)
    latencies: list[float] = []
    window = {"count": 0, "shared_memory": 0}
    done = threading.Event()

    def took(stamp: float) -> None:
        window["count"] += 1
        if window["count"] == WARMUP_MESSAGES:
            window.update(cpu0=time.process_time(), wall0=time.monotonic())
        elif window["count"] > WARMUP_MESSAGES:
            latencies.append(time.time() - stamp)
            if time.monotonic() - window["wall0"] >= seconds:
                window.update(cpu1=time.process_time(), wall1=time.monotonic())
                done.set()

    def took_sample(sample: zenoh.Sample) -> None:
        if done.is_set():
            return
        if window["count"] >= WARMUP_MESSAGES and sample.payload.as_shm() is not None:
            window["shared_memory"] += 1
        took(msgpack.unpackb(sample.payload.to_bytes())["stamp"])

    if variant == "zenoh":
        session = open_client_session(config)
        subscriber = session.declare_subscriber(topic_key(CELL, ReceiverHands), took_sample)
        print("ready", flush=True)
        done.wait()
        subscriber.undeclare()
        session.close()
    else:
        with Node("probe", config) as node:
            node.subscribe(ReceiverHands)
            if variant == "stage":
                InputWatchdog(node, (ReceiverHands,), SafetyConfig())
            print("ready", flush=True)
            for message in node.messages():
                took(message.stamp)
                if done.is_set():
                    break
    measured = window["count"] - WARMUP_MESSAGES
    lat_ms = np.asarray(latencies) * 1e3
    return {"messages": measured,
            **({"in_shared_memory": window["shared_memory"]} if variant == "zenoh" else {}),
            "cpu_us_per_message": round(1e6 * (window["cpu1"] - window["cpu0"]) / measured, 1),
            "cpu_percent": round(100 * (window["cpu1"] - window["cpu0"]) / (window["wall1"] - window["wall0"]), 1),
            "latency_ms": {"p50": round(float(np.percentile(lat_ms, 50)), 3),
                           "p99": round(float(np.percentile(lat_ms, 99)), 3)}}


def one_run(variant: str, mode: str, endpoint: str, rate_hz: float, seconds: float,
            zenoh_runtime: str | None = None, shared_memory: bool = False) -> dict[str, float]:
    """Start a receiver (with ``zenoh_runtime`` as its ``ZENOH_RUNTIME``, else on
    ``bus.zenoh_runtime``), feed it until it reports (``shared_memory``: the payloads in
    shared memory), return its report with the source's CPU per put."""
    env = dict(os.environ) if zenoh_runtime is None else {**os.environ, "ZENOH_RUNTIME": zenoh_runtime}
    receiver = subprocess.Popen(
        [sys.executable, __file__, "--role", variant, "--mode", mode, "--endpoint", endpoint, "--seconds", str(seconds)],
        stdout=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    assert receiver.stdout is not None
    if receiver.stdout.readline().strip() != "ready":
        raise RuntimeError(f"{variant} receiver did not start (exit {receiver.wait()})")
    with Node("source", bus_config(endpoint, mode)) as source:
        publisher = source.publisher(ReceiverHands) if not shared_memory else Publisher(
            SharedMemoryPut(source.session.declare_publisher(topic_key(CELL, ReceiverHands))), None)
        time.sleep(0.5)  # the receiver's subscription reaches the router
        period_s, next_s = 1.0 / rate_hz, time.monotonic()
        put_cpu_s, puts = 0.0, 0
        while receiver.poll() is None:
            started_s = time.thread_time()
            publisher.put(ReceiverHands(left=[0.9, -0.15, 1.0], right=[0.9, 0.15, 1.0]))
            put_cpu_s, puts = put_cpu_s + time.thread_time() - started_s, puts + 1
            next_s += period_s
            time.sleep(max(0.0, next_s - time.monotonic()))
    report = {**json.loads(receiver.stdout.read()), "source_put_cpu_us": round(1e6 * put_cpu_s / puts, 1)}
    if receiver.returncode != 0:
        raise RuntimeError(f"{variant} receiver failed (exit {receiver.returncode})")
    return report


def _median(rows: list[dict]) -> dict[str, float]:
    return {"cpu_us_per_message": float(np.median([r["cpu_us_per_message"] for r in rows])),
            "source_put_cpu_us": float(np.median([r["source_put_cpu_us"] for r in rows])),
            "latency_p50_ms": float(np.median([r["latency_ms"]["p50"] for r in rows])),
            "latency_p99_ms": float(np.median([r["latency_ms"]["p99"] for r in rows]))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rate", type=float, default=240.0, help="messages per second")
    parser.add_argument("--seconds", type=float, default=8.0, help="measured window of each run")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--role", choices=VARIANTS, help=argparse.SUPPRESS)
    parser.add_argument("--mode", choices=MODES, help=argparse.SUPPRESS)
    parser.add_argument("--endpoint", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.role is not None:
        print(json.dumps(receive(args.role, args.mode, args.endpoint, args.seconds)))
        return
    load_before = load_average()
    cases = [(mode, variant) for mode in MODES for variant in VARIANTS]
    runs: dict[str, dict[str, list[dict]]] = {mode: {variant: [] for variant in VARIANTS} for mode in MODES}
    on_default_threads: dict[str, list[dict]] = {variant: [] for variant in COMPARED_VARIANTS}  # peer mode
    in_shared_memory: list[dict] = []  # peer mode, the zenoh receiver
    with tempfile.TemporaryDirectory() as tmp:
        cell = LocalCell(log_dir=Path(tmp), cell=CELL)
        cell.start_router()
        try:
            for _ in range(args.repeat):
                for mode, variant in cases:
                    runs[mode][variant].append(one_run(variant, mode, cell.endpoint, args.rate, args.seconds))
                    print(mode, variant, runs[mode][variant][-1], flush=True)
                    if mode == "peer" and variant in COMPARED_VARIANTS:
                        on_default_threads[variant].append(one_run(variant, mode, cell.endpoint, args.rate, args.seconds,
                                                                   zenoh_runtime=ZENOH_DEFAULT_THREADS))
                        print(mode, variant, "zenoh-default threads", on_default_threads[variant][-1], flush=True)
                    if mode == "peer" and variant == "zenoh":
                        in_shared_memory.append(one_run(variant, mode, cell.endpoint, args.rate, args.seconds,
                                                        shared_memory=True))
                        print(mode, variant, "shared memory", in_shared_memory[-1], flush=True)
        finally:
            cell.stop()
    medians = {mode: {variant: _median(rows) for variant, rows in by_variant.items()} for mode, by_variant in runs.items()}
    default_threads = {variant: _median(rows) for variant, rows in on_default_threads.items()}
    shared_memory = _median(in_shared_memory)
    plain = medians["peer"]["zenoh"]
    results = {
        "rate_hz": args.rate, "seconds": args.seconds, "repeat": args.repeat, "modes": MODES,
        "default_mode_config": load_config()["bus"]["zenoh_config"],
        "load_average": {"before": load_before, "after": load_average()},
        "runs": runs, "median": medians,
        "ratio_cpu_node_over_zenoh": {mode: round(m["node"]["cpu_us_per_message"] / m["zenoh"]["cpu_us_per_message"], 2)
                                      for mode, m in medians.items()},
        "ratio_cpu_stage_over_node": {mode: round(m["stage"]["cpu_us_per_message"] / m["node"]["cpu_us_per_message"], 2)
                                      for mode, m in medians.items()},
        "ratio_cpu_node_peer_over_client": round(medians["peer"]["node"]["cpu_us_per_message"]
                                                 / medians["client"]["node"]["cpu_us_per_message"], 2),
        "zenoh_runtime": load_config()["bus"]["zenoh_runtime"],
        "peer_on_zenoh_default_threads": {"runs": on_default_threads, "median": default_threads,
                                          "ratio_cpu_configured_over_default": {
                                              v: round(medians["peer"][v]["cpu_us_per_message"] / m["cpu_us_per_message"], 2)
                                              for v, m in default_threads.items()}},
        "peer_zenoh_in_shared_memory": {
            "runs": in_shared_memory, "median": shared_memory,
            "ratio_receiver_cpu_shared_memory_over_socket": round(
                shared_memory["cpu_us_per_message"] / plain["cpu_us_per_message"], 2),
            "ratio_source_put_cpu_shared_memory_over_socket": round(
                shared_memory["source_put_cpu_us"] / plain["source_put_cpu_us"], 2)},
    }
    write_results("bus", results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
