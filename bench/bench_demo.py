"""The demo end to end: how human-like, how safe and how fast, HSMM and baseline side by side.

Runs ``handover demo`` for each controller on the same seeded, varied receivers (1.55-1.95 m),
one after the other on this machine, and then ``handover demo --receiver-demo`` for each
held-out take of the shipped demonstrations, three times each (a recorded person reaches,
the synthetic receiver takes hold): the robot's physical hand path against that take's human giver,
beside the offline ``eval`` RMSE of the same take. Writes bench/results/demo.json.
Usage: python bench/bench_demo.py [--handovers 20] [--skip-replay] [--replay-repeats 3]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import load_average, write_results

REPO = Path(__file__).resolve().parents[1]
HELD_OUT_PAIRS = ("P09_P10", "P11_P12")
LIKENESS_KEYS = ("peak_speed_ratio", "reach_duration_ratio", "giver_share", "giver_share_human", "receiver_peak_speed_ratio",
                 "transfer_height_error_m", "transfer_height_abs_error_m", "peak_speed_mps", "reach_duration_s")


def run_demo(controller: str, handovers: int, seed: int, extra: tuple[str, ...] = ()) -> dict:
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        result = subprocess.run(
            [sys.executable, "-m", "services.cli", "demo", "--handovers", str(handovers), "--controller",
             controller, "--seed", str(seed), "--out", out, "--json", *extra],
            capture_output=True, text=True, check=False, cwd=REPO,
        )
        wall_s = time.perf_counter() - started
    if result.returncode != 0:
        raise SystemExit(f"demo with {controller} {' '.join(extra)} failed:\n{result.stderr[-2000:]}")
    summary = json.loads(result.stdout)
    durations = [row["duration_s"] for row in summary["per_handover"]]
    likeness = summary.get("human_likeness") or {}
    return {
        "handovers": summary["handovers"],
        "succeeded": summary["succeeded"],
        "dropped": summary["dropped"],
        "timed_out": summary["timed_out"],
        "success_rate": summary["succeeded"] / summary["handovers"],
        "latency_ms": summary["latency_ms"],
        "grip_width_err_mm": summary["grip_width_err_mm"],
        "hand_speed_max_mps": summary["hand_speed_max_mps"],
        "human_likeness": {key: likeness.get(key) for key in LIKENESS_KEYS},
        "handover_duration_s": {"mean": sum(durations) / len(durations), "max": max(durations)},
        "replay": {key: value for key, value in (summary.get("replay") or {}).items() if key != "per_handover"},
        "wall_time_s": round(wall_s, 1),
        "mocap_clock": summary["mocap_clock"],
        "sim_real_time_factor": summary["sim_real_time_factor"],
        "load_average_after": load_average(),
    }


def held_out_takes() -> list[Path]:
    return sorted(p for pair in HELD_OUT_PAIRS for p in (REPO / "data" / "demos" / pair).rglob("*_double_*.csv*"))


def replay_takes(repeats: int) -> dict:
    """Each held-out take's receiver against the HSMM, ``repeats`` times: path RMSE / offline
    RMSE per replay. Repeated because one replay is a draw: the pipeline runs on the wall
    clock and the arms on the simulator's, so a late command can slow them, and the
    best-modelled takes (offline RMSE 0.03-0.045 m) swing by 0.3-0.8x between runs."""
    rows = {}
    for take in held_out_takes():
        runs = []
        for _ in range(repeats):
            run = run_demo("hsmm", 1, 0, ("--receiver-demo", str(take)))
            replay = run["replay"]
            runs.append({**replay, "succeeded": run["succeeded"], "latency_ms": run["latency_ms"],
                         "rmse_ratio": replay["path_rmse_m"] / replay["offline_rmse_m"]})
        ratios = sorted(r["rmse_ratio"] for r in runs)
        rows[take.name] = {"runs": runs, "rmse_ratios": ratios, "rmse_ratio_median": ratios[len(ratios) // 2],
                           "within_1_5x": sum(r <= 1.5 for r in ratios),
                           "succeeded": sum(r["succeeded"] for r in runs)}
    every = sorted(r for row in rows.values() for r in row["rmse_ratios"])
    return {"takes": rows, "repeats": repeats, "n_takes": len(rows), "replays": len(every),
            "within_1_5x": sum(row["within_1_5x"] for row in rows.values()),
            "takes_always_within_1_5x": sum(row["within_1_5x"] == repeats for row in rows.values()),
            "rmse_ratio_max": every[-1], "rmse_ratio_median": every[len(every) // 2]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--handovers", type=int, default=20)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--skip-replay", action="store_true", help="only the varied receivers")
    parser.add_argument("--replay-repeats", type=int, default=3, help="replays of each held-out take (default 3)")
    args = parser.parse_args()
    if args.replay_repeats < 1:
        parser.error(f"--replay-repeats must be at least 1, got {args.replay_repeats} (--skip-replay runs none)")
    results: dict = {
        "handovers_per_controller": args.handovers,
        "seed": args.seed,
        "controllers": {c: run_demo(c, args.handovers, args.seed) for c in ("hsmm", "baseline")},
    }
    if not args.skip_replay:
        results["replay_held_out"] = replay_takes(args.replay_repeats)
    write_results("demo", results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
