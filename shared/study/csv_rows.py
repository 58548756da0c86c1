"""Reading the study's CSV files: every one must name its columns, and a missing one is
refused with the whole expected layout, so the user can fix the header in one go."""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

from shared.study.errors import StudyError


def read_rows(path: Path, *, what: str, required: Sequence[str]) -> list[dict[str, str]]:
    """Rows of a CSV with a header (a spreadsheet's byte-order mark is allowed);
    StudyError names a file that cannot be read or lacks any of ``required``."""
    try:
        with Path(path).open(newline="", encoding="utf-8-sig") as stream:
            reader = csv.DictReader(stream)
            header = tuple(reader.fieldnames or ())
            rows = list(reader)
    except OSError as error:
        raise StudyError(f"cannot read {what} {path}: {error.strerror}") from None
    missing = [c for c in required if c not in header]
    if missing:
        raise StudyError(f"{what} {path} lacks column(s) {', '.join(missing)}; the layout is: {', '.join(required)}")
    return rows
