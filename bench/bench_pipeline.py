"""End to end, mocap frame -> robot/command, every service a process and the sim running,
with the transport floor (a source and four trivial relays, same router and Zenoh mode)
measured in the same run: beside the cell at 120 Hz, where the target is a ratio to it; alone
on the same router just before the cell above 120 Hz, where the target is absolute and the
floor's five processes beside it would take about 40 % of a core from the cell they measure
(``--floor-beside`` keeps it beside at every rate); at 120 Hz and 1 kHz, peer (default) and client mode;
each once with hsmm, grip and ik as three processes, once in one (``services.chain``,
``cellrun.run(chain=True)``) and once in one with the synthetic person in the simulator's
process as well (``sim --with-mocap``, ``cellrun.run(chain=True, mocap_in_sim=True)``), one
after the other; and at 120 Hz the lab topology (``cellrun.run(mesh=True)``: two linked
routers stand for the mocap PC and the robot PC, the cell and the floor split over them).

For each case it says whether the issue's targets hold: at 120 Hz p99 <= 4 ms and
<= 1.5x the floor's p99; at 1 kHz the source sent every frame, no stage dropped or
skipped anything (cellrun.DROP_COUNTERS, summed over every service's stats), every frame
became a command but those a handover start made moot by design (cellrun.BOUNDARY_COUNTERS)
and p99 <= one frame period. Writes bench/results/pipeline.json.
Usage: python bench/bench_pipeline.py [--duration 10] [--fast-duration 60] [--rates 120 1000]
       [--modes peer client] [--profile ik ...] [--no-mesh] [--no-chain] [--no-mocap-in-sim]
       [--no-floor | --floor-beside]
"""

from __future__ import annotations

import argparse
import json

from cellrun import FLOOR_APART, FLOOR_BESIDE, run
from common import RESULTS_DIR, write_results

SLOW_P99_MS, SLOW_FLOOR_RATIO = 4.0, 1.5


def verdict(case: dict) -> dict[str, object]:
    """The targets for this case's rate, each with the figure it was judged on."""
    cell = case["per_cell"]["cell0"]
    p99 = case["end_to_end_ms"]["p99"]
    lost = cell["frames_without_command"]
    boundary = sum(cell["boundary"].values())  # frames a handover start made moot, by design
    dropped = sum(cell["drops"].values()) + cell["command_seq_gaps"]
    skipped = max(0, cell["frames_expected"] - cell["frames_seen"])
    if case["rate_hz"] <= 120:
        ratio = case["ratio_p99_end_to_end_over_floor"]
        return {"p99_ms": p99, "p99_within_4_ms": p99 is not None and p99 <= SLOW_P99_MS,
                "ratio_to_floor": ratio, "ratio_within_1_5": ratio is not None and ratio <= SLOW_FLOOR_RATIO,
                "frames_without_command": lost, "at_handover_starts": boundary, "drops": dropped}
    period_ms = 1e3 / case["rate_hz"]
    return {"p99_ms": p99, "p99_within_one_frame": p99 is not None and p99 <= period_ms,
            "frames_without_command": lost, "at_handover_starts": boundary, "stage_drops": dropped,
            "source_ticks_short": skipped,
            "sustained_without_loss": dropped == 0 and skipped <= 1 and lost <= boundary}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0, help="measured seconds at 120 Hz (after warm-up)")
    parser.add_argument("--fast-duration", type=float, default=60.0, help="measured seconds above 120 Hz")
    parser.add_argument("--rates", type=float, nargs="+", default=[120.0, 1000.0])
    parser.add_argument("--modes", nargs="+", default=["peer", "client"], choices=["client", "peer"])
    floors = parser.add_mutually_exclusive_group()
    floors.add_argument("--no-floor", action="store_true", help="the pipeline alone (no relay chain at all)")
    floors.add_argument("--floor-beside", action="store_true",
                        help="the floor beside the cell at every rate (by default alone before it above 120 Hz)")
    parser.add_argument("--profile", nargs="*", default=[], help="cell0's services to sample with py-spy over the fast cases")
    parser.add_argument("--no-mesh", action="store_true",
                        help="leave out the lab topology (two linked routers, the cell split over them; 120 Hz only)")
    parser.add_argument("--no-chain", action="store_true",
                        help="leave out the cases with hsmm, grip and ik in one process (services.chain)")
    parser.add_argument("--no-mocap-in-sim", action="store_true",
                        help="leave out the cases with the chain and the synthetic person in the simulator (sim --with-mocap)")
    args = parser.parse_args()
    # (mesh, chain, mocap_in_sim)
    layouts = ([(False, False, False)] + ([] if args.no_chain else [(False, True, False)])
               + ([] if args.no_chain or args.no_mocap_in_sim else [(False, True, True)])
               + ([] if args.no_mesh else [(True, False, False)]))
    # the slow cases first, the mesh's among them: a 1 kHz case leaves the machine loaded for a while
    plan = sorted(((rate, mode, *layout) for rate in args.rates for mode in args.modes for layout in layouts
                   if rate <= 120 or not layout[0]), key=lambda case: case[0] > 120)
    cases = []
    for rate, mode, mesh, chain, mocap_in_sim in plan:
        fast = rate > 120
        case = run(cells=1, rate_hz=rate, duration_s=args.fast_duration if fast else args.duration, mode=mode,
                   floor=None if args.no_floor else FLOOR_BESIDE if args.floor_beside or not fast else FLOOR_APART,
                   profile=args.profile if fast else (), mesh=mesh, chain=chain,
                   mocap_in_sim=mocap_in_sim)
        case["verdict"] = verdict(case)
        print(json.dumps({k: case[k] for k in ("rate_hz", "mode", "topology", "stage_processes", "mocap_process",
                                               "end_to_end_ms", "floor_ms", "verdict")}), flush=True)
        cases.append(case)
    write_results("pipeline", {"cases": _merged(cases)})


def _merged(cases: list[dict]) -> list[dict]:
    """These cases, plus those of the previous results this run did not repeat (a quiet
    rerun of one rate keeps the other; each case carries its own load average)."""
    path = RESULTS_DIR / "pipeline.json"
    previous = json.loads(path.read_text(encoding="utf-8"))["cases"] if path.exists() else []
    ran = {_case_key(c) for c in cases}
    kept = [c for c in previous if _case_key(c) not in ran]
    return sorted(cases + kept, key=lambda c: (c.get("topology") == "mesh", c["rate_hz"], c["mode"] != "peer",
                                               c.get("stage_processes") == "chain", c.get("mocap_process") == "sim"))


def _case_key(case: dict) -> tuple[float, str, str, str, str]:
    return (case["rate_hz"], case["mode"], case.get("topology", "one router"),
            case.get("stage_processes", "one per stage"), case.get("mocap_process", "own"))


if __name__ == "__main__":
    main()
