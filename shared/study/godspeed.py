"""Godspeed questionnaire answers: the documented CSV layout, validation, scale scores.

The Godspeed series (Bartneck, Kulic, Croft & Zoghbi, *Int. J. Social Robotics* 1,
2009) rates a robot on five scales of 5-point semantic differentials. One row of the
answer file is one participant's questionnaire about one condition (filled in after
that condition's block of trials):

``participant, condition, anthropomorphism_1 .. anthropomorphism_5, animacy_1 ..
animacy_6, likeability_1 .. likeability_5, intelligence_1 .. intelligence_5,
safety_1 .. safety_3``

Each item is an integer 1..5 as ticked on the sheet, 5 being the right-hand word of
the pair listed in :data:`SCALES`. ``safety_3`` (quiescent .. surprised) runs the
other way round from the rest of the safety scale (5 = surprised is the *less* safe
answer), so it is reverse-scored (6 - answer) before averaging; every other item is
used as ticked. A scale's score is the mean of its items. Extra columns are ignored.

Validation reads the whole file and reports every problem (row, column, value) at
once, so one pass fixes the file; nothing is written while any remain.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shared.study.csv_rows import read_rows
from shared.study.errors import StudyError

#: scale -> item word pairs (left = 1, right = 5), in the questionnaire's order.
SCALES: dict[str, tuple[tuple[str, str], ...]] = {
    "anthropomorphism": (("fake", "natural"), ("machinelike", "humanlike"), ("unconscious", "conscious"),
                         ("artificial", "lifelike"), ("moving rigidly", "moving elegantly")),
    "animacy": (("dead", "alive"), ("stagnant", "lively"), ("mechanical", "organic"),
                ("artificial", "lifelike"), ("inert", "interactive"), ("apathetic", "responsive")),
    "likeability": (("dislike", "like"), ("unfriendly", "friendly"), ("unkind", "kind"),
                    ("unpleasant", "pleasant"), ("awful", "nice")),
    "intelligence": (("incompetent", "competent"), ("ignorant", "knowledgeable"),
                     ("irresponsible", "responsible"), ("unintelligent", "intelligent"),
                     ("foolish", "sensible")),
    "safety": (("anxious", "relaxed"), ("agitated", "calm"), ("quiescent", "surprised")),
}
REVERSED_ITEMS = frozenset({"safety_3"})
SCALE_MIN, SCALE_MAX = 1, 5
KEY_COLUMNS = ("participant", "condition")


def item_columns(scale: str) -> tuple[str, ...]:
    return tuple(f"{scale}_{i}" for i in range(1, len(SCALES[scale]) + 1))


ITEM_COLUMNS: tuple[str, ...] = tuple(c for scale in SCALES for c in item_columns(scale))
COLUMNS: tuple[str, ...] = KEY_COLUMNS + ITEM_COLUMNS


@dataclass(frozen=True)
class Answers:
    """Validated answers: ``items[r, j]`` is row r's scored answer to ``ITEM_COLUMNS[j]``."""

    participants: tuple[str, ...]
    conditions: tuple[str, ...]
    items: np.ndarray

    def scale_items(self, scale: str) -> np.ndarray:
        """(rows, items of ``scale``) scored answers."""
        columns = [ITEM_COLUMNS.index(c) for c in item_columns(scale)]
        return self.items[:, columns]

    def scores(self, scale: str) -> np.ndarray:
        """Each row's scale score: the mean of its (scored) items."""
        return self.scale_items(scale).mean(axis=1)

    def paired(self, scale: str, first: str, second: str) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
        """Participants who rated both conditions, and their scores under each (same order)."""
        scores = self.scores(scale)
        by = {(p, c): s for p, c, s in zip(self.participants, self.conditions, scores)}
        both = tuple(p for p in dict.fromkeys(self.participants) if (p, first) in by and (p, second) in by)
        return both, np.array([by[p, first] for p in both]), np.array([by[p, second] for p in both])


def read_answers(path: Path, *, conditions: tuple[str, ...] | None = None) -> Answers:
    """Read and validate an answer CSV (module doc); StudyError lists every problem found.

    ``conditions``, when given, are the only condition names accepted, and every
    participant must have rated each of them once.
    """
    rows = read_rows(path, what="answers", required=COLUMNS)
    if not rows:
        raise StudyError(f"answers {path} have a header but no rows")
    problems: list[str] = []
    items = np.zeros((len(rows), len(ITEM_COLUMNS)))
    seen: dict[tuple[str, str], int] = {}
    for r, row in enumerate(rows):
        line = r + 2
        participant = (row.get("participant") or "").strip()
        condition = (row.get("condition") or "").strip()
        if not participant:
            problems.append(f"line {line}: participant is empty")
        if not condition:
            problems.append(f"line {line}: condition is empty")
        elif conditions is not None and condition not in conditions:
            problems.append(f"line {line}: condition {condition!r} is not one of {', '.join(conditions)}")
        if (participant, condition) in seen:
            problems.append(f"line {line}: {participant} rated {condition} already on line {seen[participant, condition]}")
        seen.setdefault((participant, condition), line)
        for j, column in enumerate(ITEM_COLUMNS):
            text = (row.get(column) or "").strip()
            if not text:
                problems.append(f"line {line}: {column} is missing")
                continue
            try:
                value = int(text)
            except ValueError:
                problems.append(f"line {line}: {column}={text!r} is not an integer {SCALE_MIN}..{SCALE_MAX}")
                continue
            if not SCALE_MIN <= value <= SCALE_MAX:
                problems.append(f"line {line}: {column}={value} is outside {SCALE_MIN}..{SCALE_MAX}")
                continue
            items[r, j] = SCALE_MIN + SCALE_MAX - value if column in REVERSED_ITEMS else value
    if conditions is not None:
        for participant in dict.fromkeys(p for p, _ in seen):
            lacking = [c for c in conditions if (participant, c) not in seen]
            if participant and lacking:
                problems.append(f"{participant} has no answers for {', '.join(lacking)}")
    if problems:
        raise StudyError(f"answers {path}: {len(problems)} problem(s):\n  " + "\n  ".join(problems))
    return Answers(tuple(row["participant"].strip() for row in rows),
                   tuple(row["condition"].strip() for row in rows), items)


def cronbach_alpha(items: np.ndarray) -> float:
    """Internal consistency of one scale: ``k/(k-1) * (1 - sum(item variances) / variance(total))``.

    ``items`` is (respondents, k items); sample variances (ddof 1). NaN when it is
    undefined: fewer than two items or respondents, or totals without variance.
    """
    items = np.asarray(items, dtype=float)
    respondents, k = items.shape
    if k < 2 or respondents < 2:
        return float("nan")
    total_variance = items.sum(axis=1).var(ddof=1)
    if total_variance == 0:
        return float("nan")
    return float(k / (k - 1) * (1.0 - items.var(axis=0, ddof=1).sum() / total_variance))
