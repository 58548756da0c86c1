"""Trial logs gather a participant's runs; a trial run again replaces its row."""

from __future__ import annotations

import dataclasses

import pytest

from shared.study.errors import StudyError
from shared.study.trial_log import TrialRecord, merge_records, read_trial_records, write_trial_log


def record(trial: int, outcome: str = "succeeded") -> TrialRecord:
    return TrialRecord(participant="P01", trial=trial, block=1 + (trial > 3), condition="hsmm", object="book",
                       trial_id=f"P01-{trial}", handover_index=trial, outcome=outcome, duration_s=2.0,
                       requested_at_s=1.0, started_at_s=1.5, ended_at_s=3.5, start_wait_s=0.5, plans_hsmm=90,
                       plans_baseline=0, recording=f"trial_{trial:02d}.mcap", recorded_messages=500)


def test_runs_merge_in_trial_order_and_a_repeat_replaces(tmp_path) -> None:
    write_trial_log([record(4), record(5)], tmp_path)
    merged = merge_records(read_trial_records(tmp_path), [record(1), record(5, "dropped")])
    assert [(r.trial, r.outcome) for r in merged] == [(1, "succeeded"), (4, "succeeded"), (5, "dropped")]
    write_trial_log(merged, tmp_path)
    assert read_trial_records(tmp_path) == merged
    header = (tmp_path / "trials.csv").read_text().splitlines()[0].split(",")
    assert header == [f.name for f in dataclasses.fields(TrialRecord)]


def test_a_foreign_trials_json_is_refused_not_overwritten(tmp_path) -> None:
    (tmp_path / "trials.json").write_text('[{"who": "else"}]')
    with pytest.raises(StudyError, match="move it away"):
        read_trial_records(tmp_path)
    assert read_trial_records(tmp_path / "nothing-yet") == []
