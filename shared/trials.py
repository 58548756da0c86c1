"""Which handover the cell starts next: the next object in turn, or a requested trial.

A study drives the cell one trial at a time by publishing ``event/trial_request``
with detail ``trial`` (an id, e.g. ``P01-3``), ``object`` and ``controller``. The
simulated cell starts its next handover with that object and names the controller
and trial in ``event/handover_start``, so the chosen planner alone publishes
(services/planning.py). With ``await_requests`` the cell starts nothing on its own:
after each handover it holds until the next request. Without it a request, if one
is pending, replaces the next object in turn.

A request is checked here, not in the simulator: a bad one is refused with a
reason and the cell carries on. Requests are re-sent until the start is seen (a
sample published before the subscriber is matched is lost), so a repeat of the
pending or the last started trial is ignored.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

from shared.objects import object_names

CONTROLLERS = ("hsmm", "baseline")
TRIAL_REQUEST = "trial_request"


@dataclass(frozen=True)
class NextTrial:
    """The object of the next handover and what its ``handover_start`` adds to the detail."""

    object_name: str
    detail: dict[str, str]


class TrialRequests:
    """Pure bookkeeping of the next handover; the sim service feeds it events."""

    def __init__(self, objects: Sequence[str], *, await_requests: bool = False) -> None:
        self._cycle = itertools.cycle(objects)
        self.await_requests = await_requests
        self._pending: NextTrial | None = None
        self._last_started: str | None = None

    def request(self, detail: dict | None) -> str | None:
        """Take a trial request; the reason it was refused, else None (also for a repeat)."""
        detail = detail or {}
        trial, name, controller = detail.get("trial"), detail.get("object"), detail.get("controller")
        if not isinstance(trial, str) or not trial:
            return "trial_request needs a non-empty 'trial' id"
        if name not in object_names():
            return f"trial {trial}: unknown object {name!r}; known: {', '.join(object_names())}"
        if controller not in CONTROLLERS:
            return f"trial {trial}: controller {controller!r} is not one of {', '.join(CONTROLLERS)}"
        if trial != self._last_started:
            self._pending = NextTrial(name, {"trial": trial, "controller": controller})
        return None

    def next_trial(self) -> NextTrial | None:
        """What to start now: the pending request, else the next object in turn, or None
        (wait) when the cell only runs requested trials."""
        if self._pending is not None:
            chosen, self._pending = self._pending, None
            self._last_started = chosen.detail["trial"]
            return chosen
        if self.await_requests:
            return None
        return NextTrial(next(self._cycle), {})
