"""Soak: 10 minutes (bounded) of handovers on a secured local cell with faults at random.

Kills and restarts services, freezes them, sends garbage bursts from every service
identity and restarts the router (services/cli/demo/soak.py); writes bench/results/soak.json:
faults injected by kind, handovers ended and succeeded, drops, commands outside the
joint limits (must be 0) and recovery times (fault over -> next robot command).
Usage: python bench/bench_soak.py [--minutes 10] [--seed 0]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common import write_results  # noqa: E402

from services.cli.demo.soak import run_soak  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="how long (at most 30)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    minutes = min(max(args.minutes, 0.5), 30.0)
    with tempfile.TemporaryDirectory() as out:
        results = run_soak(minutes * 60.0, Path(out), seed=args.seed)
    path = write_results("soak", results)
    print({k: v for k, v in results.items() if k != "faults"})
    print(f"wrote {path}")
    if results["commands_outside_limits"]:
        raise SystemExit("commands outside the joint limits")


if __name__ == "__main__":
    main()
