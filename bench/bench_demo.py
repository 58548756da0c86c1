"""The demo end to end: success rate, grip width, hand speed and latency, HSMM vs baseline.

Runs ``handover demo`` for each controller on the same seeded, varied receivers,
one after the other on this machine, with the simulated servos as they are by
default (PD on each command) and with velocity feed-forward
(``sim.velocity_feedforward``), and writes bench/results/demo.json.
Usage: python bench/bench_demo.py [--handovers 20]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from common import write_results

SERVO_MODES = {"pd": [], "feedforward": ["--set", "sim.velocity_feedforward=true"]}


def run_demo(controller: str, handovers: int, seed: int, extra: list[str]) -> dict:
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        result = subprocess.run(
            [sys.executable, "-m", "services.cli", "demo", "--handovers", str(handovers), "--controller",
             controller, "--seed", str(seed), "--out", out, "--json", *extra],
            capture_output=True, text=True, check=False,
        )
        wall_s = time.perf_counter() - started
    if result.returncode != 0:
        raise SystemExit(f"demo with {controller} failed:\n{result.stderr[-2000:]}")
    summary = json.loads(result.stdout)
    durations = [row["duration_s"] for row in summary["per_handover"]]
    return {
        "handovers": summary["handovers"],
        "succeeded": summary["succeeded"],
        "dropped": summary["dropped"],
        "timed_out": summary["timed_out"],
        "success_rate": summary["succeeded"] / summary["handovers"],
        "latency_ms": summary["latency_ms"],
        "grip_width_err_mm": summary["grip_width_err_mm"],
        "hand_speed_max_mps": summary["hand_speed_max_mps"],
        "handover_duration_s": {"mean": sum(durations) / len(durations), "max": max(durations)},
        "wall_time_s": round(wall_s, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--handovers", type=int, default=20)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    results = {
        "handovers_per_controller": args.handovers,
        "seed": args.seed,
        "servo_modes": {
            mode: {c: run_demo(c, args.handovers, args.seed, extra) for c in ("hsmm", "baseline")}
            for mode, extra in SERVO_MODES.items()
        },
    }
    write_results("demo", results)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
