"""The study plan: which participant meets which controller with which object, in what order.

Godspeed rates a *controller*, so each participant meets the conditions in blocks
(all trials of one controller, then the questionnaire, then the next), and the
objects in turn within each block. Both orders are counterbalanced with balanced
Latin squares (Williams 1949):

- **condition order** per participant: row ``p mod R_c`` of the square over the
  conditions;
- **object order** in block ``b`` of participant ``p``: row ``(p + b) mod R_o`` of
  the square over the objects, so a participant's blocks do not repeat one order.

A Williams square over ``n`` items has every item once in every position and,
for even ``n``, every item right after every other item exactly once. For odd
``n`` no single square achieves the second property: the square is followed by
its mirror image (each row reversed), giving ``2n`` rows in which every item is in
every position twice and follows every other item exactly twice. So with the
paper's two controllers ``R_c = 2`` and with three objects ``R_o = 6``: a plan is
fully balanced when the participant count is a multiple of ``lcm(R_c, R_o)``
(here 6); :attr:`StudyPlan.balanced` says whether it is.

The seed only decides which label plays which item of the squares (a relabelling
keeps every balance property), so two seeds give different but equally balanced
plans.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shared.contract import CONTROLLERS
from shared.study.csv_rows import read_rows
from shared.study.errors import StudyError

CONDITIONS_DEFAULT = CONTROLLERS
PLAN_COLUMNS = ("participant", "trial", "block", "condition", "object")


def balanced_latin_square(n: int) -> list[list[int]]:
    """Rows of a Williams design over items ``0..n-1`` (``n`` rows if even, ``2n`` if odd).

    The first row zig-zags ``0, 1, n-1, 2, n-2, ...``; row ``i`` adds ``i`` modulo
    ``n``. For odd ``n`` the mirrored rows follow.
    """
    if n < 1:
        raise StudyError(f"a Latin square needs at least one item, got {n}")
    first = [0]
    low, high = 1, n - 1
    while len(first) < n:
        first.append(low)
        low += 1
        if len(first) < n:
            first.append(high)
            high -= 1
    rows = [[(item + shift) % n for item in first] for shift in range(n)]
    if n % 2:
        rows += [row[::-1] for row in rows]
    return rows


@dataclass(frozen=True)
class Trial:
    """One planned handover: ``trial`` counts from 1 within a participant, as ``block`` does."""

    participant: str
    trial: int
    block: int
    condition: str
    object: str


@dataclass(frozen=True)
class StudyPlan:
    """Every trial of every participant, in order."""

    trials: tuple[Trial, ...]
    conditions: tuple[str, ...]
    objects: tuple[str, ...]

    @property
    def participants(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(t.participant for t in self.trials))

    @property
    def cycle(self) -> int:
        """Participants per full round of both squares."""
        return math.lcm(len(balanced_latin_square(len(self.conditions))),
                        len(balanced_latin_square(len(self.objects))))

    @property
    def balanced(self) -> bool:
        return len(self.participants) % self.cycle == 0

    def of(self, participant: str) -> list[Trial]:
        """One participant's trials in order; StudyError names the known participants."""
        trials = [t for t in self.trials if t.participant == participant]
        if not trials:
            raise StudyError(f"no participant {participant!r} in the plan; known: {', '.join(self.participants)}")
        return trials


def participant_id(index: int) -> str:
    return f"P{index + 1:02d}"


def make_plan(participants: int, *, conditions: Sequence[str] = CONDITIONS_DEFAULT,
              objects: Sequence[str], seed: int = 0) -> StudyPlan:
    """Blocked, counterbalanced trials for ``participants`` people (see the module doc)."""
    if participants < 1:
        raise StudyError(f"participants must be >= 1, got {participants}")
    for kind, labels in (("conditions", conditions), ("objects", objects)):
        if not labels:
            raise StudyError(f"{kind} must name at least one entry")
        if len(set(labels)) != len(labels):
            raise StudyError(f"{kind} repeat an entry: {', '.join(labels)}")
    rng = np.random.default_rng(seed)
    condition_labels = [conditions[i] for i in rng.permutation(len(conditions))]
    object_labels = [objects[i] for i in rng.permutation(len(objects))]
    condition_rows = balanced_latin_square(len(conditions))
    object_rows = balanced_latin_square(len(objects))
    trials = []
    for p in range(participants):
        number = 1
        for block, c in enumerate(condition_rows[p % len(condition_rows)], start=1):
            for o in object_rows[(p + block - 1) % len(object_rows)]:
                trials.append(Trial(participant_id(p), number, block, condition_labels[c], object_labels[o]))
                number += 1
    return StudyPlan(tuple(trials), tuple(conditions), tuple(objects))


def write_plan(plan: StudyPlan, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(PLAN_COLUMNS)
        for t in plan.trials:
            writer.writerow((t.participant, t.trial, t.block, t.condition, t.object))
    return path


def read_plan(path: Path) -> StudyPlan:
    """A plan CSV as written by :func:`write_plan`; StudyError lists every bad row."""
    rows = read_rows(path, what="plan", required=PLAN_COLUMNS)
    trials, problems = [], []
    for line, row in enumerate(rows, start=2):
        try:
            trials.append(Trial(row["participant"].strip(), int(row["trial"]), int(row["block"]),
                                row["condition"].strip(), row["object"].strip()))
        except (TypeError, ValueError):
            problems.append(f"line {line}: trial and block must be integers")
    if problems:
        raise StudyError(f"plan {path}: " + "; ".join(problems))
    return StudyPlan(tuple(trials), tuple(dict.fromkeys(t.condition for t in trials)),
                     tuple(dict.fromkeys(t.object for t in trials)))
