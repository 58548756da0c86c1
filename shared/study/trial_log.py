"""The trial log ``study run`` writes: one row per trial, as CSV and as JSON.

Both files are rewritten after every trial, so an interrupted session keeps every
trial that ended, and a participant's log gathers every run into their folder (one
block now, the next after the questionnaire): a trial run again replaces its row. ``outcome`` is the cell's (``succeeded``, ``dropped``,
``timed_out``) or the runner's own when the cell never said: ``no_start`` (no
``handover_start`` for the trial within the timeout) or ``no_end``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from shared.study.csv_rows import read_rows
from shared.study.errors import StudyError


@dataclass(frozen=True)
class TrialRecord:
    """What happened in one planned trial; times are wall clock [s since epoch]."""

    participant: str
    trial: int
    block: int
    condition: str
    object: str
    trial_id: str
    handover_index: int | None
    outcome: str
    duration_s: float | None  # the cell's own measure, start to end of the handover
    requested_at_s: float
    started_at_s: float | None
    ended_at_s: float | None
    start_wait_s: float | None  # request to handover_start
    plans_hsmm: int  # plan/hands per controller answering the trial's frames (origin >= start)
    plans_baseline: int
    recording: str
    recorded_messages: int


TRIAL_COLUMNS = tuple(f.name for f in fields(TrialRecord))


def write_trial_log(records: Sequence[TrialRecord], folder: Path) -> tuple[Path, Path]:
    """``trials.csv`` and ``trials.json`` in ``folder``; returns both paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    csv_path, json_path = folder / "trials.csv", folder / "trials.json"
    with csv_path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.DictWriter(stream, fieldnames=TRIAL_COLUMNS)
        writer.writeheader()
        for record in records:
            writer.writerow({k: "" if v is None else v for k, v in asdict(record).items()})
    json_path.write_text(json.dumps([asdict(r) for r in records], indent=2) + "\n", encoding="utf-8")
    return csv_path, json_path


def read_trial_records(folder: Path) -> list[TrialRecord]:
    """The records of ``folder/trials.json``, none if there is no such file yet."""
    path = Path(folder) / "trials.json"
    if not path.exists():
        return []
    try:
        return [TrialRecord(**row) for row in json.loads(path.read_text(encoding="utf-8"))]
    except (OSError, ValueError, TypeError) as error:
        raise StudyError(f"{path} is not a trial log this version wrote ({error}); move it away to start afresh") from None


def merge_records(earlier: Sequence[TrialRecord], new: Sequence[TrialRecord]) -> list[TrialRecord]:
    """``earlier`` with ``new`` added, a repeated trial replaced, in trial order."""
    by_trial = {r.trial_id: r for r in earlier} | {r.trial_id: r for r in new}
    return sorted(by_trial.values(), key=lambda r: (r.participant, r.trial))


def read_trial_logs(paths: Sequence[Path]) -> list[dict]:
    """Rows of one or more ``trials.csv`` files; StudyError names a file that is not one."""
    rows: list[dict] = []
    for path in paths:
        rows.extend(read_rows(path, what="trial log", required=("participant", "condition", "outcome", "duration_s")))
    return rows
