"""Scale on one machine: N full cells (each mocap, hsmm, grip, ik and its own sim) on one
router at 120 Hz; p99 mocap -> robot/command and every loss for N = 1, 2, 4, 8, the
transport floor measured alone on the same router just before them (the goal, 4 cells
within 8 ms, is absolute; beside them its five processes would load the cores the cells
share; ``--floor-beside`` puts it there), the CPU each kind of process took, and py-spy CPU profiles of
some of cell0's services (``--profile``: by default its simulator, each cell's largest
consumer, and its ik, or the chain that runs it). Each N runs in each layout, one after the
other: hsmm, grip and ik as three processes per cell, in one (``services.chain``), and in one
with the synthetic person in the simulator's process (``sim --with-mocap``).
Writes bench/results/cells.json.
Usage: python bench/bench_cells.py [--duration 10] [--cells 1 2 4 8] [--mode peer] [--profile sim ik]
       [--stage-processes one-per-stage chain chain+mocap-in-sim] [--floor-beside]
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict

from cellrun import FLOOR_APART, FLOOR_BESIDE, run

from services.cli.demo.cell import CellError
from common import write_results

LAYOUTS = {"one-per-stage": (False, False), "chain": (True, False), "chain+mocap-in-sim": (True, True)}
"""``--stage-processes``: hsmm, grip and ik as three processes per cell, or in one; and
whether the cell's synthetic person runs in its simulator's process (``mocap_in_sim``)."""


def cpu_by_kind(cpu: dict[str, float]) -> dict[str, float]:
    """Percent of one core per kind of process (every cell's ik together, ...); 200 = both cores."""
    totals: dict[str, float] = defaultdict(float)
    for name, percent in cpu.items():
        totals[name.split("/")[0] if name.startswith("floor") else name.rsplit("/", 1)[-1]] += percent
    return {kind: round(v, 1) for kind, v in sorted(totals.items(), key=lambda item: -item[1])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--cells", type=int, nargs="+", default=[1, 2, 4, 8])
    parser.add_argument("--rate", type=float, default=120.0)
    parser.add_argument("--mode", default="peer", choices=["client", "peer"])
    parser.add_argument("--profile", nargs="*", default=["sim", "ik"], help="cell0's services to sample with py-spy")
    parser.add_argument("--stage-processes", nargs="+", default=list(LAYOUTS), choices=list(LAYOUTS),
                        help="hsmm, grip and ik as a process each, in one (services.chain), in one with the "
                             "person in the simulator (sim --with-mocap), or each in turn")
    parser.add_argument("--floor-beside", action="store_true", help="the floor beside the cells, not alone before them")
    args = parser.parse_args()
    rows: list[dict[str, object]] = []
    results = {"rate_hz": args.rate, "mode": args.mode, "duration_s": args.duration, "rows": rows}
    for n, layout in ((n, layout) for n in args.cells for layout in args.stage_processes):
        try:
            case = run(cells=n, rate_hz=args.rate, duration_s=args.duration, mode=args.mode,
                       startup_s=60.0 + 30.0 * n, profile=args.profile, chain=LAYOUTS[layout][0],
                       mocap_in_sim=LAYOUTS[layout][1], floor=FLOOR_BESIDE if args.floor_beside else FLOOR_APART)
        except CellError as error:  # the machine could not even start N cells: that is the answer for N
            rows.append({"cells": n, "stage_processes": layout, "failed": str(error).splitlines()[0]})
            write_results("cells", results)
            continue
        cells = case["per_cell"].values()
        rows.append({
            "cells": n, "stage_processes": layout, "load_average_during": case["load_average_during"],
            "steal_percent_during": case["steal_percent_during"],
            "end_to_end_ms": case["end_to_end_ms"], "floor_ms": case["floor_ms"], "floor_run": case["floor_run"],
            "frames_seen": sum(c["frames_seen"] for c in cells), "frames_expected": n * int(args.rate * args.duration),
            "frames_without_command": sum(c["frames_without_command"] for c in cells),
            "drops_total": {k: sum(c["drops"][k] for c in cells) for k in next(iter(cells))["drops"]},
            "boundary_total": {k: sum(c["boundary"][k] for c in cells) for k in next(iter(cells))["boundary"]},
            "cpu_percent_by_kind": cpu_by_kind(case["cpu_percent_of_one_core"]),
            "per_stage_cell0": case["per_cell"].get("cell0", {}).get("per_stage"),
            "profiles": case.get("profiles"),
        })
        print(json.dumps({k: rows[-1][k] for k in ("cells", "stage_processes", "end_to_end_ms", "floor_ms",
                                                    "frames_without_command",
                                                    "drops_total", "cpu_percent_by_kind")}), flush=True)
        write_results("cells", results)  # after each N: a later N that fails keeps the earlier rows


if __name__ == "__main__":
    main()
