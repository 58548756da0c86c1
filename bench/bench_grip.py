"""Grip solve time (p50, p99): cvxpy's solve, the same compiled problem solved from its canonical
data (``direct_solve``), the full step with its closed-form fast path, and the bare formula;
same inputs, with and without binding bounds.

Writes bench/results/grip.json. Run: .venv/bin/python bench/bench_grip.py
"""

from __future__ import annotations


import json
import time

import numpy as np

from shared.grip import GripConfig, closed_form_hands
from shared.grip.step import GripStep
from common import write_results

N = 500
LEFT0, RIGHT0 = np.array([0.40, 0.18, 0.95]), np.array([0.40, -0.18, 0.95])


def _inputs(binding: bool, rng: np.random.Generator) -> list[tuple[np.ndarray, np.ndarray]]:
    """Small moves (nothing binds) or large forward jumps (the step bound binds)."""
    scale, bias = (0.1, np.array([0.1, 0.0, 0.0])) if binding else (0.003, np.zeros(3))
    return [(LEFT0 + bias + rng.normal(0, scale, 3), RIGHT0 + bias + rng.normal(0, scale, 3)) for _ in range(N)]


def _percentiles_us(samples: list[float]) -> dict[str, float]:
    arr = np.array(samples) * 1e6
    return {"p50": float(np.percentile(arr, 50)), "p99": float(np.percentile(arr, 99))}


def _time_step(config: GripConfig, inputs: list[tuple[np.ndarray, np.ndarray]]) -> tuple[dict[str, float], set[str]]:
    step = GripStep(config)
    samples, statuses = [], set()
    for pred_left, pred_right in inputs:
        step.reset(LEFT0, RIGHT0)  # every sample starts from the same state: same problem for both paths
        start = time.perf_counter()
        res = step.step(pred_left, pred_right)
        samples.append(time.perf_counter() - start)
        statuses.add(res.status)
    return _percentiles_us(samples), statuses


def _time_closed_form(inputs: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, float]:
    grip = LEFT0 - RIGHT0
    samples = []
    for pred_left, pred_right in inputs:
        start = time.perf_counter()
        closed_form_hands(pred_left, pred_right, grip)
        samples.append(time.perf_counter() - start)
    return _percentiles_us(samples)


def main() -> dict[str, object]:
    rng = np.random.default_rng(0)
    results: dict[str, object] = {
        "samples": N,
        "unit": "microseconds per step",
    }
    for binding in (False, True):
        inputs = _inputs(binding, rng)
        case: dict[str, object] = {"closed_form_formula": _time_closed_form(inputs)}
        for solver in ("CLARABEL", "OSQP"):
            config = GripConfig(solver=solver, closed_form_fast_path=False, direct_solve=False)
            timing, statuses = _time_step(config, inputs)
            case[f"cvxpy_{solver.lower()}"] = {**timing, "statuses": sorted(statuses)}
        timing, statuses = _time_step(GripConfig(closed_form_fast_path=False), inputs)
        case["canonical_clarabel"] = {**timing, "statuses": sorted(statuses)}
        timing, statuses = _time_step(GripConfig(), inputs)
        case["grip_step_fast_path"] = {**timing, "statuses": sorted(statuses)}
        clarabel = case["cvxpy_clarabel"]["p50"]  # type: ignore[index]
        case["ratio_cvxpy_clarabel_over_fast_path_p50"] = clarabel / case["grip_step_fast_path"]["p50"]  # type: ignore[index]
        case["ratio_cvxpy_clarabel_over_canonical_p50"] = clarabel / case["canonical_clarabel"]["p50"]  # type: ignore[index]
        results["binding" if binding else "not_binding"] = case
    write_results("grip", results)
    return results


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
