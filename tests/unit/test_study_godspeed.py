"""Godspeed answers: validation with clear errors, scale scores, alpha, Wilcoxon."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from scipy import stats

from shared.study.analysis import analyse_answers, wilcoxon_test
from shared.study.godspeed import COLUMNS, ITEM_COLUMNS, cronbach_alpha, read_answers
from shared.study.errors import StudyError

CONDITIONS = ("hsmm", "baseline")
# likeability per participant (every likeability item ticked the same)
LIKE_HSMM = [5, 4, 4, 3, 5, 4]
LIKE_BASELINE = [3, 3, 4, 2, 2, 3]


def write_answers(path, rows: list[dict]) -> None:
    with path.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def answer_rows() -> list[dict]:
    rng = np.random.default_rng(0)
    rows = []
    for i, (a, b) in enumerate(zip(LIKE_HSMM, LIKE_BASELINE)):
        for condition, like in (("hsmm", a), ("baseline", b)):
            row = {"participant": f"P{i + 1:02d}", "condition": condition}
            for column in ITEM_COLUMNS:
                row[column] = like if column.startswith("likeability") else int(rng.integers(1, 6))
            rows.append(row)
    return rows


def test_wilcoxon_matches_darwins_zea_mays_textbook_example() -> None:
    """Darwin's cross- vs self-fertilised Zea mays height differences (eighths of an inch),
    as analysed in Fisher, *The Design of Experiments* (1935), section 17.

    By hand: the absolute differences are all distinct; sorted they are 6 8 14 16 23 24 28
    29 41 48 49 56 60 67 75, so the two negative ones (-48, -67) have ranks 10 and 14:
    W- = 24, W+ = 120 - 24 = 96, W = min = 24. Wilcoxon's table for n = 15 (two-sided)
    gives critical values 25 at alpha 0.05 and 19 at 0.02: 19 < 24 <= 25, so
    0.02 < p <= 0.05. Rank-biserial r = (96 - 24) / 120 = 0.6.
    """
    differences = np.array([49, -67, 8, 16, 6, 23, 28, 41, 14, 29, 56, 24, 75, 60, -48])
    test = wilcoxon_test("cross", "self", differences, np.zeros_like(differences))
    assert test.statistic_w == 24.0
    assert 0.02 < test.p_value <= 0.05
    assert test.rank_biserial == pytest.approx(0.6)
    assert test.n == test.n_nonzero == 15


def test_cronbach_alpha_equals_hoyts_anova_form() -> None:
    """Hoyt (1941): alpha = 1 - MS_residual / MS_persons of the persons x items two-way
    ANOVA without replication, computed here from sums of squares, independently of the
    variance formula under test."""
    items = np.array([[4, 5, 4, 3], [2, 3, 3, 2], [5, 5, 4, 5], [3, 3, 2, 3], [1, 2, 2, 1], [4, 4, 5, 4]], float)
    n, k = items.shape
    grand = items.mean()
    ss_persons = k * ((items.mean(axis=1) - grand) ** 2).sum()
    ss_items = n * ((items.mean(axis=0) - grand) ** 2).sum()
    ss_residual = ((items - grand) ** 2).sum() - ss_persons - ss_items
    hoyt = 1 - (ss_residual / ((n - 1) * (k - 1))) / (ss_persons / (n - 1))
    assert cronbach_alpha(items) == pytest.approx(hoyt, rel=1e-12)
    assert 0.9 < hoyt < 1.0  # these items agree closely
    assert np.isnan(cronbach_alpha(items[:, :1]))


def test_analyse_reports_known_medians_and_wilcoxon(tmp_path) -> None:
    """Likeability by hand: hsmm sorted 3 4 4 4 5 5 (median 4, quartiles by linear
    interpolation 4.0 and 4.75), baseline 2 2 3 3 3 4 (3; 2.25, 3.0). Differences
    2 1 0 1 3 1: the zero drops, ranks of 1 1 1 2 3 are 2 2 2 4 5, all positive, so W = 0."""
    path = tmp_path / "answers.csv"
    write_answers(path, answer_rows())
    report = analyse_answers(read_answers(path, conditions=CONDITIONS), CONDITIONS)
    like = report["likeability"]
    assert like["conditions"]["hsmm"] == {"n": 6, "median": 4.0, "q1": 4.0, "q3": 4.75, "iqr": 0.75}
    assert like["conditions"]["baseline"] == {"n": 6, "median": 3.0, "q1": 2.25, "q3": 3.0, "iqr": 0.75}
    test = like["tests"][0]
    assert (test["first"], test["second"], test["n"], test["n_nonzero"], test["W"]) == ("hsmm", "baseline", 6, 5, 0.0)
    assert test["rank_biserial"] == 1.0
    assert test["p"] == pytest.approx(stats.wilcoxon([2, 1, 1, 3, 1]).pvalue)
    assert like["cronbach_alpha"] == pytest.approx(1.0)  # identical items
    assert set(report) == {"anthropomorphism", "animacy", "likeability", "intelligence", "safety"}


def test_safety_3_is_reverse_scored(tmp_path) -> None:
    rows = answer_rows()[:2]
    for row in rows:
        row.update(safety_1=5, safety_2=5, safety_3=1)  # relaxed, calm, quiescent: all safe
    path = tmp_path / "answers.csv"
    write_answers(path, rows)
    assert read_answers(path).scores("safety").tolist() == [5.0, 5.0]


def test_bad_answers_list_every_problem_and_touch_nothing(tmp_path) -> None:
    rows = answer_rows()
    rows[0]["animacy_2"] = 7
    rows[1]["likeability_3"] = ""
    rows[2]["safety_1"] = "four"
    rows[3]["condition"] = "hsm"
    rows.append(dict(rows[4]))  # P03 rates hsmm twice
    path = tmp_path / "answers.csv"
    write_answers(path, rows)
    before = path.read_bytes()
    with pytest.raises(StudyError) as caught:
        read_answers(path, conditions=CONDITIONS)
    message = str(caught.value)
    for expected in ("line 2: animacy_2=7 is outside 1..5", "line 3: likeability_3 is missing",
                     "line 4: safety_1='four' is not an integer", "line 5: condition 'hsm' is not one of",
                     "line 14: P03 rated hsmm already on line 6", "P02 has no answers for baseline"):
        assert expected in message
    assert path.read_bytes() == before


def test_missing_columns_name_the_layout(tmp_path) -> None:
    path = tmp_path / "answers.csv"
    path.write_text("participant,condition,likeability_1\nP01,hsmm,3\n")
    with pytest.raises(StudyError, match="lacks column.*anthropomorphism_1.*the layout is"):
        read_answers(path)
