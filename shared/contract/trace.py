"""Per-stage latency from the ``trace`` that forwarded messages carry (pure: testable offline).

Each row ``[stage, received_s, published_s]`` was written by one stage with its own
clock, so a stage's own time (publish - receive) needs no clock agreement; the hop
into it (its receive - the previous stage's publish, or the mocap frame's ``origin``
for the first stage) and the time since the frame assume the clocks agree, as
``origin`` itself does.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from shared.contract.messages import Message

MS_PER_S = 1000.0
_KINDS = ("in_ms", "stage_ms", "since_origin_ms")


def _percentiles(values_s: list[float]) -> dict[str, float]:
    array = np.asarray(values_s) * MS_PER_S
    return {"p50": round(float(np.percentile(array, 50)), 3), "p99": round(float(np.percentile(array, 99)), 3)}


def stage_latencies(messages: Iterable[Message]) -> dict[str, dict[str, object]]:
    """Per stage (in pipeline order): p50/p99 [ms] of the hop in, the stage itself and the
    time since the mocap frame at its publish, and how many messages said so."""
    samples: dict[str, dict[str, list[float]]] = {}
    for message in messages:
        previous_s = message.origin
        for stage, received_s, published_s in message.trace or ():
            per_stage = samples.setdefault(stage, {kind: [] for kind in _KINDS})
            per_stage["in_ms"].append(received_s - previous_s)
            per_stage["stage_ms"].append(published_s - received_s)
            per_stage["since_origin_ms"].append(published_s - message.origin)
            previous_s = published_s
    return {
        stage: {"count": len(kinds["stage_ms"]), **{kind: _percentiles(values) for kind, values in kinds.items()}}
        for stage, kinds in samples.items()
    }
