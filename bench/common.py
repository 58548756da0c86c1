"""What every benchmark records: the machine it ran on, and one JSON file per benchmark.

Numbers are only comparable within one file (ratios measured side by side in
one run); the machine block says where they came from.
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path

import numpy as np

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def cpu_model() -> str:
    """The processor's marketing name where /proc/cpuinfo has it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def load_average() -> list[float]:
    """1, 5 and 15 minute load averages: timings taken with load near the core count are upper bounds."""
    return [round(x, 2) for x in os.getloadavg()]


def machine_info() -> dict[str, object]:
    return {
        "load_average_at_write": load_average(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "numpy": np.__version__,
    }


def write_results(name: str, results: dict) -> Path:
    """Write ``bench/results/<name>.json`` with the machine block first."""
    RESULTS_DIR.mkdir(parents=True, exist_ok=True)
    path = RESULTS_DIR / f"{name}.json"
    path.write_text(json.dumps({"machine": machine_info(), **results}, indent=2) + "\n", encoding="utf-8")
    return path
