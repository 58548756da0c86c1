"""End to end, mocap frame -> robot/command, every service a process and the sim running,
with the transport floor (a source and four trivial relays, same router and Zenoh mode)
measured beside it in the same run; at 120 Hz and 1 kHz, client and peer mode.

Writes bench/results/pipeline.json. Short by default; the issue's figures want
``--duration 60`` on a quiet machine.
Usage: python bench/bench_pipeline.py [--duration 10] [--rates 120 1000] [--modes client peer]
"""

from __future__ import annotations

import argparse
import json

from cellrun import run
from common import write_results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0, help="measured seconds per case (after warm-up)")
    parser.add_argument("--rates", type=float, nargs="+", default=[120.0, 1000.0])
    parser.add_argument("--modes", nargs="+", default=["client", "peer"], choices=["client", "peer"])
    args = parser.parse_args()
    cases = [run(cells=1, rate_hz=rate, duration_s=args.duration, mode=mode) for rate in args.rates for mode in args.modes]
    results = {"cases": cases}
    write_results("pipeline", results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
