"""Which handover the cell starts next: objects in turn, or the trial a study asked for."""

from __future__ import annotations

from shared.trials import TrialRequests


def test_requests_replace_the_next_object_and_repeats_are_ignored() -> None:
    trials = TrialRequests(("clothes", "book"))
    assert trials.next_trial().object_name == "clothes"
    assert trials.request({"trial": "P01-1", "object": "stool", "controller": "baseline"}) is None
    chosen = trials.next_trial()
    assert (chosen.object_name, chosen.detail) == ("stool", {"trial": "P01-1", "controller": "baseline"})
    assert trials.request({"trial": "P01-1", "object": "stool", "controller": "baseline"}) is None  # re-sent
    assert trials.next_trial().object_name == "book"  # back to the objects in turn


def test_awaiting_cell_starts_only_requested_trials() -> None:
    trials = TrialRequests(("clothes",), await_requests=True)
    assert trials.next_trial() is None
    trials.request({"trial": "P02-4", "object": "book", "controller": "hsmm"})
    assert trials.next_trial().detail["controller"] == "hsmm"
    assert trials.next_trial() is None


def test_bad_requests_are_refused_with_the_reason() -> None:
    trials = TrialRequests(("clothes",), await_requests=True)
    assert "needs a non-empty 'trial'" in trials.request({"object": "book", "controller": "hsmm"})
    assert "unknown object 'piano'; known:" in trials.request({"trial": "t", "object": "piano", "controller": "hsmm"})
    assert "controller 'pid' is not one of hsmm, baseline" in trials.request(
        {"trial": "t", "object": "book", "controller": "pid"})
    assert trials.request(None) is not None
    assert trials.next_trial() is None  # nothing bad got queued
