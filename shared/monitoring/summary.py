"""The demo's JSON summary, computed from what the monitor saw (pure: testable offline)."""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.contract import GripPlan, HandoverEnd, RobotCommand
from shared.contract.trace import stage_latencies
from shared.data.demonstration import Demonstration
from shared.learning.likeness import HumanReference, human_likeness, path_metrics
from shared.monitoring.monitor import Trace
from shared.monitoring.tracks import handover_tracks

MM_PER_M = 1000.0
MS_PER_S = 1000.0
SIM_REAL_TIME_MIN = 0.9
"""A simulator slower than this share of real time moves the arms that much slower in
wall-clock time: against a receiver that moves by the wall clock (``mocap.clock: wall``)
the robot's pace is then the machine's as much as the controller's."""


def _stats(values: list[float], scale: float, names: tuple[str, ...]) -> dict[str, float | None]:
    if not values:
        return dict.fromkeys(names)
    array = np.asarray(values) * scale
    pick = {"max": np.max, "mean": np.mean, "p50": lambda a: np.percentile(a, 50),
            "p99": lambda a: np.percentile(a, 99)}
    return {name: round(float(pick[name](array)), 4) for name in names}


def summarize(trace: Trace, *, requested: int, controller: str, recording: str | None,
              reference: HumanReference | None = None, replayed: Demonstration | None = None,
              replayed_offline_rmse_m: float | None = None) -> dict[str, Any]:
    """The fields of DESIGN.md's ``demo`` JSON, and per-handover and per-service detail.

    With the human ``reference`` (the model card's) it adds ``human_likeness``; with the
    ``replayed`` demonstration whose receiver the cell played, ``replay``: the robot's
    physical hand path against that take's human giver, beside the offline ``eval`` RMSE
    of the same take (``replayed_offline_rmse_m``) when given."""
    ends = [s.message.detail.to_wire() for s in trace.of(HandoverEnd)][:requested]
    hold_max_m = [float(d["robot_hold_width_error_max_m"]) for d in ends]
    hold_mean_m = [float(d["robot_hold_width_error_mean_m"]) for d in ends]
    planned_m = [s.message.width_error_m for s in trace.of(GripPlan) if s.message.width_error_m is not None]
    return {
        "controller": controller,
        "handovers": len(ends),
        "requested": requested,
        "succeeded": sum(bool(d.get("succeeded")) for d in ends),
        "dropped": sum(bool(d.get("dropped")) for d in ends),
        "timed_out": sum(d.get("outcome") == "timed_out" for d in ends),
        "grip_width_err_mm": {
            "max": round(max(hold_max_m) * MM_PER_M, 4) if hold_max_m else None,
            "mean": round(float(np.mean(hold_mean_m)) * MM_PER_M, 4) if hold_mean_m else None,
        },
        "grip_width_err_under_receiver_contact_mm": _stats(
            [float(d["receiver_contact_width_error_max_m"]) for d in ends
             if d.get("receiver_contact_width_error_max_m") is not None], MM_PER_M, ("max", "mean")),
        "planned_grip_width_err_mm": _stats(planned_m, MM_PER_M, ("max", "mean")),
        "hand_speed_max_mps": _stats([float(d["hand_speed_max_mps"]) for d in ends], 1.0, ("max", "mean")),
        "latency_ms": _stats(trace.latencies_s, MS_PER_S, ("p50", "p99")),
        "latency_per_stage": stage_latencies(s.message for s in trace.of(RobotCommand)),
        "recording": recording,
        "per_handover": ends,
        "per_service": dict(sorted(trace.stats.items())),
        "sim_real_time_factor": _sim_real_time(trace.stats),
        "undecodable_messages": trace.undecodable,
        **_human_comparison(trace, requested, reference, replayed, replayed_offline_rmse_m),
    }


def _sim_real_time(stats: dict[str, dict[str, int]]) -> float | None:
    """The sim's simulated over wall-clock time (its ``real_time_permille``), None without a sim."""
    permille = stats.get("sim", {}).get("real_time_permille")
    return None if permille is None else permille / 1000


def _human_comparison(trace: Trace, requested: int, reference: HumanReference | None,
                      replayed: Demonstration | None, offline_rmse_m: float | None) -> dict[str, Any]:
    tracks = handover_tracks(trace)[:requested]
    out: dict[str, Any] = {}
    if reference is not None:
        out["human_likeness"] = human_likeness(tracks, reference)
    if replayed is not None:
        rows = [path_metrics(track, replayed) for track in tracks]
        rmse = [r["path_rmse_m"] for r in rows]
        arrival = [r["arrival_time_error_s"] for r in rows if r["arrival_time_error_s"] is not None]
        out["replay"] = {
            "demonstration": replayed.name,
            "path_rmse_m": round(float(np.median(rmse)), 4) if rmse else None,
            "path_dtw_m": round(float(np.median([r["path_dtw_m"] for r in rows])), 4) if rows else None,
            "arrival_time_error_s": round(float(np.median(arrival)), 4) if arrival else None,
            "offline_rmse_m": None if offline_rmse_m is None else round(offline_rmse_m, 4),
            "per_handover": rows,
        }
    return out
