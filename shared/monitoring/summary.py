"""The demo's JSON summary, computed from what the monitor saw (pure: testable offline)."""

from __future__ import annotations

from typing import Any

import numpy as np

from shared.contract import GripPlan, HandoverEnd
from shared.monitoring.monitor import Trace

MM_PER_M = 1000.0
MS_PER_S = 1000.0


def _stats(values: list[float], scale: float, names: tuple[str, ...]) -> dict[str, float | None]:
    if not values:
        return dict.fromkeys(names)
    array = np.asarray(values) * scale
    pick = {"max": np.max, "mean": np.mean, "p50": lambda a: np.percentile(a, 50),
            "p99": lambda a: np.percentile(a, 99)}
    return {name: round(float(pick[name](array)), 4) for name in names}


def summarize(trace: Trace, *, requested: int, controller: str, recording: str | None) -> dict[str, Any]:
    """The fields of DESIGN.md's ``demo`` JSON, and per-handover and per-service detail."""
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
        "planned_grip_width_err_mm": _stats(planned_m, MM_PER_M, ("max", "mean")),
        "hand_speed_max_mps": _stats([float(d["hand_speed_max_mps"]) for d in ends], 1.0, ("max", "mean")),
        "latency_ms": _stats(trace.latencies_s, MS_PER_S, ("p50", "p99")),
        "recording": recording,
        "per_handover": ends,
        "per_service": dict(sorted(trace.stats.items())),
        "undecodable_messages": trace.undecodable,
    }
