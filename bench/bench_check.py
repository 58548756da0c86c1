"""How long ``handover check`` and ``handover export`` take on the golden recordings.

Writes bench/results/check.json. Run: .venv/bin/python bench/bench_check.py [--repeat N]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from common import write_results

from shared.recording.check import check_recording
from shared.recording.foxglove_export import export_foxglove

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "golden"


def _best_of(repeat: int, run) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per recording (the best counts)")
    args = parser.parse_args()
    results = {}
    with tempfile.TemporaryDirectory() as scratch:
        for path in sorted(GOLDEN.glob("*.mcap")):
            check_s, report = _best_of(args.repeat, lambda: check_recording(path))
            export_s, summary = _best_of(args.repeat, lambda: export_foxglove(path, Path(scratch) / "view.mcap"))
            results[path.stem] = {
                "bytes": path.stat().st_size,
                "outputs_checked": report.checked,
                "exact": report.ok,
                "check_s": round(check_s, 3),
                "check_us_per_output": round(1e6 * check_s / max(report.checked, 1), 1),
                "export_s": round(export_s, 3),
                "export_messages": sum(summary.messages.values()),
            }
    print(write_results("check", {"repeat": args.repeat, "recordings": results}))


if __name__ == "__main__":
    main()
