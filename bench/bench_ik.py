"""IK step time (p50, p99) with and without self-collision avoidance (trimmed capsule pairs), and while holding (relative-pose
tasks on), same target sequence.

Writes bench/results/ik.json. Run: .venv/bin/python bench/bench_ik.py
"""

from __future__ import annotations


import json
import time

import numpy as np

from shared.kinematics import BimanualIK, IkConfig
from common import write_results

STEPS = 400
ROUNDS = 5  # the sweep repeated: 2000 timed steps, so that a p99 is not a handful of samples
DT_S = 0.01


def _targets(*, rigid: bool) -> list[tuple[np.ndarray, np.ndarray]]:
    """A handover-like sweep: hands reach forward, come together (unless ``rigid``: an
    object is held, the hands keep their distance), go back."""
    out = []
    for i in range(STEPS):
        s = 0.5 - 0.5 * np.cos(2 * np.pi * i / STEPS)
        mid = np.array([0.40 + 0.25 * s, 0.0, 0.95 + 0.1 * s])
        half = np.array([0.0, 0.18 if rigid else 0.18 - 0.08 * s, 0.0])
        out.append((mid + half, mid - half))
    return out


def _run(config: IkConfig, *, holding: bool = False) -> dict[str, float]:
    ik = BimanualIK(config)
    q = np.array(config.rest_posture_rad)
    if holding:
        ik.hold(q)
    samples, errors = [], []
    for left, right in _targets(rigid=holding) * ROUNDS:
        start = time.perf_counter()
        res = ik.step(left, right, left - right, q, DT_S)
        samples.append(time.perf_counter() - start)
        errors.append(max(res.error_left_m, res.error_right_m))
        q = res.q
    ms = np.array(samples) * 1e3
    return {"p50_ms": float(np.percentile(ms, 50)), "p99_ms": float(np.percentile(ms, 99)),
            "tracking_error_p99_mm": float(np.percentile(errors, 99) * 1e3),
            "collision_pairs": ik.model.collision_pair_count if config.self_collisions else 0}


def main() -> dict[str, object]:
    with_coll = _run(IkConfig(self_collisions=True))
    without = _run(IkConfig(self_collisions=False))
    holding = _run(IkConfig(self_collisions=True), holding=True)
    results = {
        "steps": STEPS * ROUNDS,
        "dt_s": DT_S,
        "with_self_collisions": with_coll,
        "without_self_collisions": without,
        "with_self_collisions_holding": holding,
        "ratio_p50_with_over_without": with_coll["p50_ms"] / without["p50_ms"],
    }
    write_results("ik", results)
    return results


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
