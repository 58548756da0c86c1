"""The transport floor: a source and a chain of trivial relays, plain zenoh + msgpack.

Each relay decodes the map, re-encodes it and publishes it on the next key, as a
pipeline stage would with no work to do. ``bench_pipeline.py`` and ``bench_cells.py``
start it beside the real pipeline, on the same router in the same mode, and time
``stamp`` -> arrival at the end of the chain.
Usage: python bench/relay_chain.py ENDPOINT MODE PREFIX ROLE [ARG]
  ROLE source RATE_HZ  (publishes PREFIX/0)   ROLE relay I  (PREFIX/I -> PREFIX/I+1)
"""

from __future__ import annotations

import json
import signal
import sys
import threading
import time

import msgpack
import zenoh


def open_session(endpoint: str, mode: str) -> zenoh.Session:
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("connect/endpoints", json.dumps([endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    if mode == "peer":
        config.insert_json5("listen/endpoints", json.dumps(["tcp/127.0.0.1:0"]))
    return zenoh.open(config)


def main() -> None:
    endpoint, mode, prefix, role, arg = sys.argv[1:6]
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    with open_session(endpoint, mode) as session:
        if role == "source":
            publisher = session.declare_publisher(f"{prefix}/0")
            period_s, seq, next_s = 1.0 / float(arg), 0, time.monotonic()
            while not stop.is_set():
                publisher.put(msgpack.packb({"v": 1, "seq": seq, "stamp": time.time(), "q": [0.1] * 14}))
                seq += 1
                next_s += period_s
                time.sleep(max(0.0, next_s - time.monotonic()))
        else:
            index = int(arg)
            publisher = session.declare_publisher(f"{prefix}/{index + 1}")

            def forward(sample: zenoh.Sample) -> None:
                try:
                    publisher.put(msgpack.packb(msgpack.unpackb(sample.payload.to_bytes())))
                except zenoh.ZError:  # a sample still in flight while the session closes
                    pass

            subscriber = session.declare_subscriber(f"{prefix}/{index}", forward)
            stop.wait()
            subscriber.undeclare()


if __name__ == "__main__":
    main()
