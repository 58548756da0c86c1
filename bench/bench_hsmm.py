"""Benchmark: online HSMM step time and memory versus sequence length, next to a reference
that recomputes the batch forward over the whole history each step, plus the training time
on the shipped set. Two steps are timed: the HSMM's own (readout of the emission densities
and GMR means from the features, forward recursion, GMR mixture: the compiled
``OnlineForward.step_features``) and the planner's around it (features, transfer coupling,
meeting height, plan limits, integration). The planner is timed as built on the model (its rate,
no limits) and as the hsmm service builds it from config/ (control rate, plan limits,
TCP hands). Writes bench/results/hsmm.json.

Run: python bench/bench_hsmm.py
"""

from __future__ import annotations


import json
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from shared.config import load_config  # noqa: E402
from shared.data import load_dataset, resample  # noqa: E402
from shared.learning import OnlineFeatures, OnlineForward, forward, load_model  # noqa: E402
from shared.learning.readout import AffineReadout  # noqa: E402
from shared.learning.training import train  # noqa: E402
from shared.planning import HsmmPlanner, PlannerInput  # noqa: E402
from shared.stages.planning import hsmm_stage  # noqa: E402
from common import write_results

LENGTHS = (100, 1000, 10000)
TIMED_STEPS = 200
REFERENCE_REPEATS = 3


def _stream(demos, rate_hz: float, n: int) -> list[PlannerInput]:  # type: ignore[no-untyped-def]
    """n observations: held-out handovers played back to back (robot hands from the human), each
    with the receiver's stature, as the synthetic receivers send it (the meeting height runs)."""
    frames = []
    for d in (resample(x, rate_hz) for x in demos):
        frames += [PlannerInput(0.0, d.receiver_left[t], d.receiver_right[t], d.giver_left[t], d.giver_right[t], d.object[t],
                                receiver_height_m=d.receiver_height_m)
                   for t in range(len(d))]
    return [frames[i % len(frames)] for i in range(n)]


def _percentiles_us(samples_ns: list[int]) -> dict[str, float]:
    arr = np.array(samples_ns) / 1e3
    return {"p50_us": float(np.percentile(arr, 50)), "p99_us": float(np.percentile(arr, 99))}


def _last_step_times_ns(step, inputs: list) -> list[int]:  # type: ignore[no-untyped-def, type-arg]
    """``step`` called on each input in turn; the times of the last TIMED_STEPS calls."""
    times = []
    for i, item in enumerate(inputs):
        t0 = time.perf_counter_ns()
        step(item)
        if i >= len(inputs) - TIMED_STEPS:
            times.append(time.perf_counter_ns() - t0)
    return times


def bench_online(make_planner, stream: list[PlannerInput]) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
    rows = []
    for n in LENGTHS:
        planner = make_planner()
        times = _last_step_times_ns(planner.step, stream[:n])
        tracemalloc.start()
        planner.reset()
        for obs in stream[:50]:
            planner.step(obs)
        base = tracemalloc.get_traced_memory()[0]
        for obs in stream[50:n]:
            planner.step(obs)
        grown = tracemalloc.get_traced_memory()[0] - base
        tracemalloc.stop()
        rows.append({"steps": n, **_percentiles_us(times), "state_bytes": planner.state_bytes,
                     "traced_growth_bytes_after_warmup": int(grown)})
    return rows


def _features(model, stream: list[PlannerInput], rate_hz: float) -> list[np.ndarray]:  # type: ignore[no-untyped-def]
    features = OnlineFeatures(model.layout, rate_hz, model.dist_ref_m)
    return [features.step(o.receiver_left, o.receiver_right, o.robot_left, o.robot_right, o.object) for o in stream]


def bench_hsmm_step(model, stream: list[PlannerInput], rate_hz: float) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
    """The HSMM's step alone on the planner's features: readout, forward, GMR mixture."""
    feats = _features(model, stream, rate_hz)
    rows = []
    for n in LENGTHS:
        online = OnlineForward(model.hsmm.marginal(model.input_dims), rate_hz, AffineReadout.from_model(model))
        times = _last_step_times_ns(online.step_features, feats[:n])
        rows.append({"steps": n, **_percentiles_us(times), "state_bytes": online.state_bytes})
    return rows


def bench_reference(model, stream: list[PlannerInput]) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
    """Step cost of recomputing the batch forward over all t observations (grows with t)."""
    marginal = model.hsmm.marginal(model.input_dims)
    table = marginal.duration_table(model.rate_hz)
    feats = _features(model, stream, model.rate_hz)
    log_b = marginal.log_emission(model.normaliser.apply(np.array(feats), model.input_dims))
    rows = []
    for n in LENGTHS:
        times = []
        for _ in range(REFERENCE_REPEATS):
            t0 = time.perf_counter_ns()
            forward(marginal, log_b[:n], table)
            times.append(time.perf_counter_ns() - t0)
        rows.append({"steps": n, **_percentiles_us(times), "history_bytes": int(log_b[:n].nbytes)})
    return rows


def main() -> dict[str, object]:
    model_path = ROOT / "models" / "hsmm" / "default.npz"
    model = load_model(model_path)
    demos, _ = load_dataset(ROOT / "data" / "demos", pairs=("P09_P10", "P11_P12"))
    stream = _stream(demos, model.rate_hz, max(LENGTHS))
    online = bench_online(lambda: HsmmPlanner(model), stream)
    tree = load_config()
    service = hsmm_stage(tree).planner
    service_stream = _stream(demos, service.rate_hz, max(LENGTHS))
    service_online = bench_online(lambda: hsmm_stage(tree).planner, service_stream)
    hsmm_step = {"model_rate": bench_hsmm_step(model, stream, model.rate_hz),
                 "service_rate": bench_hsmm_step(model, service_stream, service.rate_hz)}
    reference = bench_reference(model, stream)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = train(ROOT / "data" / "demos", Path(tmp) / "m.npz")
        train_s = time.perf_counter() - t0
    result = {
        "model": {"path": str(model_path.relative_to(ROOT)), "rate_hz": model.rate_hz, "states": model.hsmm.n_states,
                  "duration_steps_D": model.hsmm.marginal(model.input_dims).duration_table(model.rate_hz).max_steps,
                  "input_dim": model.layout.input_dim},
        "hsmm_step": hsmm_step,
        "online_step": online,
        "online_step_service_config": {"rate_hz": service.rate_hz,
                                       "duration_steps_D": model.hsmm.marginal(model.input_dims).duration_table(service.rate_hz).max_steps,
                                       "rows": service_online},
        "reference_full_recompute_step": reference,
        "training": {"seconds_including_load": train_s, "demonstrations": report.n_demonstrations,
                     "fit_seconds_reported": report.training_time_s},
    }
    write_results("hsmm", result)
    return result


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
