"""Compare the HSMM planner and the baseline with the human giver on held-out pairs.

Both planners run closed loop, as on the robot: they start at the human giver's first
pose, integrate their own predictions, and see the receiver's recorded hands (and the
recorded object) as input. They hold the object until the human giver let go (the end of
the giver's transfer label), as the gripper state tells them on the robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.data.dataset import load_dataset
from shared.data.demonstration import Demonstration, resample
from shared.errors import DatasetError
from shared.learning.features import mid_transfer_index
from shared.learning.metrics import arrival_time_s, dtw_m, mean_squared_jerk, rmse_m
from shared.learning.model import TrainedModel, load_model
from shared.planning import BaselinePlanner, HsmmPlanner, Planner, PlannerInput
from shared.learning.plots import plot_run

ARRIVAL_TOLERANCE_M = 0.05
RETREAT = 2


@dataclass(frozen=True)
class Rollout:
    """Closed-loop positions (T, 6: left xyz, right xyz) and phase probabilities (T, K)."""

    positions: NDArray[np.float64]
    phase: NDArray[np.float64]


def rollout(planner: Planner, demo: Demonstration) -> Rollout:
    """Run ``planner`` over a demonstration at the planner's rate, from the giver's start pose."""
    planner.reset()
    left, right = demo.giver_left[0], demo.giver_right[0]
    positions, phases = [], []
    for t in range(len(demo)):
        positions.append(np.concatenate([left, right]))
        out = planner.step(PlannerInput(float(demo.time_s[t]), demo.receiver_left[t], demo.receiver_right[t],
                                        left, right, demo.object[t], robot_holds=bool(demo.phase[t] != RETREAT),
                                        receiver_height_m=demo.receiver_height_m, giver_height_m=demo.giver_height_m))
        left, right = out.left, out.right
        phases.append(out.phase)
    return Rollout(np.array(positions), np.array(phases))


def transfer_point(demo: Demonstration) -> NDArray[np.float64]:
    """The human giver's hand centre at the middle transfer frame."""
    i = mid_transfer_index(demo)
    return 0.5 * (demo.giver_left[i] + demo.giver_right[i])


def _controller_metrics(pos: NDArray[np.float64], demo: Demonstration) -> dict[str, float]:
    """One rollout against the human giver. ``transfer_height_error_m``: |z| of the planned
    hand centre minus the human giver's at the middle transfer frame (where both hold)."""
    human = np.hstack([demo.giver_left, demo.giver_right])
    point = transfer_point(demo)
    centre = 0.5 * (pos[:, :3] + pos[:, 3:])
    t_human = arrival_time_s(0.5 * (human[:, :3] + human[:, 3:]), point, demo.rate_hz, ARRIVAL_TOLERANCE_M)
    t_pred = arrival_time_s(centre, point, demo.rate_hz, ARRIVAL_TOLERANCE_M)
    return {"rmse_m": rmse_m(pos, human), "dtw_m": dtw_m(pos, human),
            "arrival_error_s": abs(t_pred - t_human), "jerk_m2ps6": mean_squared_jerk(pos, demo.rate_hz),
            "transfer_height_error_m": abs(float(centre[mid_transfer_index(demo), 2] - point[2]))}


def _aggregate(rows: list[dict[str, float]]) -> dict[str, float]:
    """Means over rollouts, except the height error (median: the target is on the median),
    plus ``arrival_rate``: the share of rollouts whose hand centre came within
    ``ARRIVAL_TOLERANCE_M`` of the human giver's transfer point."""
    out: dict[str, float] = {}
    for key in rows[0]:
        values = np.array([r[key] for r in rows])
        finite = values[np.isfinite(values)]
        reduce = np.median if key == "transfer_height_error_m" else np.mean
        out[key] = float(reduce(finite)) if finite.size else float("nan")
    arrivals = np.array([r["arrival_error_s"] for r in rows])
    out["arrival_rate"] = float(np.mean(np.isfinite(arrivals)))
    out["n_demonstrations"] = len(rows)
    return out


def evaluate_model(model: TrainedModel, demos: list[Demonstration], out_dir: str | Path | None = None,
                   max_plots: int = 4, baseline_speed_mps: float = 0.5) -> dict[str, Any]:
    """Metrics of both planners on ``demos`` (any rate; resampled to the model's)."""
    if not demos:
        raise DatasetError("no demonstration to evaluate on")
    rows: dict[str, list[dict[str, float]]] = {"hsmm": [], "baseline": []}
    pair_rows: dict[str, dict[str, list[dict[str, float]]]] = {}
    human_jerk, hits, frames, plots = [], 0, 0, []
    hsmm = HsmmPlanner(model)
    baseline = BaselinePlanner(model.rate_hz, speed_limit_mps=baseline_speed_mps, standoff_m=float(model.dist_ref_m[0]))
    for i, demo in enumerate(resample(d, model.rate_hz) for d in demos):
        runs = {"hsmm": rollout(hsmm, demo), "baseline": rollout(baseline, demo)}
        for name, run in runs.items():
            metrics = _controller_metrics(run.positions, demo)
            rows[name].append(metrics)
            pair_rows.setdefault(demo.pair, {"hsmm": [], "baseline": []})[name].append(metrics)
        hits += int(np.sum(runs["hsmm"].phase.argmax(axis=1) == demo.phase))
        frames += len(demo)
        human_jerk.append(mean_squared_jerk(np.hstack([demo.giver_left, demo.giver_right]), demo.rate_hz))
        if out_dir is not None and i < max_plots:
            plots.append(str(plot_run(Path(out_dir) / f"{demo.name.replace('#', '_')}.png", demo.name, demo.time_s,
                                      np.hstack([demo.giver_left, demo.giver_right]), runs["hsmm"].positions,
                                      runs["baseline"].positions, runs["hsmm"].phase, demo.phase)))
    result: dict[str, Any] = {name: _aggregate(r) for name, r in rows.items()}
    result["human"] = {"jerk_m2ps6": float(np.mean(human_jerk))}
    result["phase_accuracy"] = hits / frames
    result["n_demonstrations"] = len(demos)
    result["pairs"] = sorted({d.pair for d in demos})
    result["margin"] = {"rmse_m": result["baseline"]["rmse_m"] - result["hsmm"]["rmse_m"],
                        "dtw_m": result["baseline"]["dtw_m"] - result["hsmm"]["dtw_m"]}
    result["per_pair"] = {pair: {name: _aggregate(r) for name, r in by_name.items()}
                          for pair, by_name in sorted(pair_rows.items())}
    result["plots"] = plots
    return result


def evaluate(dataset_dir: str | Path, model_path: str | Path, out_dir: str | Path | None = None,
             pairs: tuple[str, ...] | None = None, max_plots: int = 4) -> dict[str, Any]:
    """Evaluate a saved model on the dataset's held-out pairs (those its card did not
    train on), or on ``pairs``; PNG plots go to ``out_dir`` when given."""
    model = load_model(model_path)
    demos, summary = load_dataset(dataset_dir)
    trained = set(model.card.get("data", {}).get("train_pairs", []))
    chosen = [d for d in demos if (d.pair in pairs if pairs is not None else d.pair not in trained)]
    if not chosen:
        raise DatasetError(f"no held-out demonstration under {dataset_dir} (trained on {sorted(trained)}); "
                           f"pairs present: {sorted({d.pair for d in demos})}")
    result = evaluate_model(model, chosen, out_dir, max_plots)
    result["files_skipped"] = [r.path for r in summary.skipped]
    return result
