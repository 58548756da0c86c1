"""The study plan is counterbalanced: balanced Latin squares, blocks per condition."""

from __future__ import annotations

from collections import Counter

import pytest

from shared.study.errors import StudyError
from shared.study.plan import balanced_latin_square, make_plan, read_plan, write_plan


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6])
def test_williams_square_balances_position_and_succession(n: int) -> None:
    rows = balanced_latin_square(n)
    assert len(rows) == (n if n % 2 == 0 else 2 * n)
    per_row = len(rows) // n
    for position in range(n):
        assert Counter(row[position] for row in rows) == {item: per_row for item in range(n)}
    successions = Counter((row[i], row[i + 1]) for row in rows for i in range(n - 1))
    expected = {(a, b): per_row for a in range(n) for b in range(n) if a != b}
    assert successions == expected  # every item follows every other equally often


def test_plan_balances_conditions_and_objects_per_position() -> None:
    objects = ("clothes", "book", "stool")  # odd: six object orders
    plan = make_plan(12, objects=objects, seed=3)
    assert plan.cycle == 6 and plan.balanced
    for participant in plan.participants:
        trials = plan.of(participant)
        assert Counter((t.condition, t.object) for t in trials) == {(c, o): 1 for c in plan.conditions for o in objects}
        assert [t.trial for t in trials] == list(range(1, 7))
        # blocked: the questionnaire rates one controller at a time
        assert len({t.condition for t in trials if t.block == 1}) == 1
    by_position = Counter((t.trial, t.condition) for t in plan.trials)
    assert set(by_position.values()) == {6}  # each condition in each position for half the people
    within_block = Counter((t.block, (t.trial - 1) % 3, t.object) for t in plan.trials)
    assert set(within_block.values()) == {4}  # each object in each slot of each block equally often


def test_seed_relabels_but_stays_balanced() -> None:
    a = make_plan(6, objects=("clothes", "book", "stool"), seed=0)
    b = make_plan(6, objects=("clothes", "book", "stool"), seed=1)
    assert a.trials != b.trials and a.balanced and b.balanced
    assert make_plan(6, objects=("clothes", "book", "stool"), seed=1) == b


def test_unbalanced_count_is_reported_and_plan_round_trips(tmp_path) -> None:
    plan = make_plan(4, objects=("clothes", "book", "stool"))
    assert not plan.balanced
    assert read_plan(write_plan(plan, tmp_path / "plan.csv")).trials == plan.trials


def test_bad_requests_are_refused() -> None:
    with pytest.raises(StudyError, match="participants"):
        make_plan(0, objects=("book",))
    with pytest.raises(StudyError, match="repeat"):
        make_plan(2, objects=("book", "book"))
    with pytest.raises(StudyError, match="known: P01, P02"):
        make_plan(2, objects=("book",)).of("P07")
