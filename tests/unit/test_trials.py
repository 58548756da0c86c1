"""Which handover the cell starts next: objects in turn, or the trial a study asked for."""

from __future__ import annotations

from shared.contract import TrialRequestDetail
from shared.sim.trials import NextTrial, TrialRequests


def request(trial: str, name: str, controller: str) -> TrialRequestDetail:
    return TrialRequestDetail(trial=trial, object=name, controller=controller)


def test_requests_replace_the_next_object_and_repeats_are_ignored() -> None:
    trials = TrialRequests(("clothes", "book"))
    assert trials.next_trial() == NextTrial("clothes")
    assert trials.request(request("P01-1", "stool", "baseline")) is None
    assert trials.next_trial() == NextTrial("stool", "P01-1", "baseline")
    assert trials.request(request("P01-1", "stool", "baseline")) is None  # re-sent
    assert trials.next_trial() == NextTrial("book")  # back to the objects in turn


def test_awaiting_cell_starts_only_requested_trials() -> None:
    trials = TrialRequests(("clothes",), await_requests=True)
    assert trials.next_trial() is None
    trials.request(request("P02-4", "book", "hsmm"))
    assert trials.next_trial().controller == "hsmm"
    assert trials.next_trial() is None


def test_bad_requests_are_refused_with_the_reason() -> None:
    trials = TrialRequests(("clothes",), await_requests=True)
    assert "needs a non-empty 'trial'" in trials.request(request("", "book", "hsmm"))
    assert "unknown object 'piano'; known:" in trials.request(request("t", "piano", "hsmm"))
    assert "controller 'pid' is not one of hsmm, baseline" in trials.request(request("t", "book", "pid"))
    assert trials.next_trial() is None  # nothing bad got queued
