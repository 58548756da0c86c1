"""Scale on one machine: N full cells (each mocap, hsmm, grip, ik and its own sim) on one
router at 120 Hz; p99 mocap -> robot/command and drops for N = 1, 2, 4, 8, the transport
floor beside them. Writes bench/results/cells.json.
Usage: python bench/bench_cells.py [--duration 10] [--cells 1 2 4 8] [--mode client]
"""

from __future__ import annotations

import argparse
import json

from cellrun import run

from services.cli.demo.cell import CellError
from common import write_results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--cells", type=int, nargs="+", default=[1, 2, 4, 8])
    parser.add_argument("--rate", type=float, default=120.0)
    parser.add_argument("--mode", default="client", choices=["client", "peer"])
    args = parser.parse_args()
    rows: list[dict[str, object]] = []
    results = {"rate_hz": args.rate, "mode": args.mode, "duration_s": args.duration, "rows": rows}
    for n in args.cells:
        try:
            case = run(cells=n, rate_hz=args.rate, duration_s=args.duration, mode=args.mode, startup_s=60.0 + 30.0 * n)
        except CellError as error:  # the machine could not even start N cells: that is the answer for N
            rows.append({"cells": n, "failed": str(error).splitlines()[0]})
            write_results("cells", results)
            continue
        drops = {k: sum(c["drops"][k] for c in case["per_cell"].values()) for k in next(iter(case["per_cell"].values()))["drops"]}
        rows.append({"cells": n, "end_to_end_ms": case["end_to_end_ms"], "floor_ms": case["floor_ms"],
                     "drops_total": drops, "commands_per_cell": {k: c["commands"] for k, c in case["per_cell"].items()},
                     "expected_commands_per_cell": case["expected_commands_per_cell"],
                     "per_stage_cell0": case["per_cell"].get("cell0", {}).get("per_stage")})
        write_results("cells", results)  # after each N: a later N that fails keeps the earlier rows
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
