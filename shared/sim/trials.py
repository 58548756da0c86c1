"""Which handover the cell starts next: the next object in turn, or a requested trial.

A study drives the cell one trial at a time with ``event/trial_request``
(:class:`~shared.contract.TrialRequest`: ``trial`` id, ``object``, ``controller``).
The simulated cell starts its next handover with that object and names the
controller and trial in ``event/handover_start``, so the chosen planner alone
publishes (shared/stages/planning.py). With ``await_requests`` the cell starts nothing
on its own: after each handover it holds until the next request. Without it a
request, if one is pending, replaces the next object in turn.

The contract checks a request's fields; what only the cell knows (its objects, its
controllers) is checked here, and a bad request is refused with a reason while the
cell carries on. Requests are re-sent until the start is seen (a sample published
before the subscriber is matched is lost), so a repeat of the pending or the last
started trial is ignored.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

from shared.contract import CONTROLLERS, TrialRequestDetail
from shared.objects import object_names


@dataclass(frozen=True)
class NextTrial:
    """The object of the next handover and, for a requested trial, its id and controller."""

    object_name: str
    trial: str | None = None
    controller: str | None = None


class TrialRequests:
    """Pure bookkeeping of the next handover; the sim service feeds it requests."""

    def __init__(self, objects: Sequence[str], *, await_requests: bool = False) -> None:
        self._cycle = itertools.cycle(objects)
        self.await_requests = await_requests
        self._pending: NextTrial | None = None
        self._last_started: str | None = None

    def request(self, detail: TrialRequestDetail) -> str | None:
        """Take a trial request; the reason it was refused, else None (also for a repeat)."""
        if not detail.trial:
            return "trial_request needs a non-empty 'trial' id"
        if detail.object not in object_names():
            return f"trial {detail.trial}: unknown object {detail.object!r}; known: {', '.join(object_names())}"
        if detail.controller not in CONTROLLERS:
            return f"trial {detail.trial}: controller {detail.controller!r} is not one of {', '.join(CONTROLLERS)}"
        if detail.trial != self._last_started:
            self._pending = NextTrial(detail.object, detail.trial, detail.controller)
        return None

    def next_trial(self) -> NextTrial | None:
        """What to start now: the pending request, else the next object in turn, or None
        (wait) when the cell only runs requested trials."""
        if self._pending is not None:
            chosen, self._pending = self._pending, None
            self._last_started = chosen.trial
            return chosen
        if self.await_requests:
            return None
        return NextTrial(next(self._cycle))
