"""What ``handover study analyse`` reports: per-scale medians and IQR per condition,
Cronbach's alpha per scale, paired Wilcoxon signed-rank tests with an effect size,
and the trial outcomes per condition.

Godspeed scale scores are ordinal means of 5-point items, so the report uses medians
and quartiles and a rank test rather than means and a t-test. The test is
``scipy.stats.wilcoxon`` (two-sided, zero differences dropped as Wilcoxon did); its
statistic W is the smaller of the positive and negative rank sums. The effect size is
the matched-pairs rank-biserial correlation (Kerby, *Comprehensive Psychology* 3,
2014): ``(R+ - R-) / (R+ + R-)`` over the same ranks, positive when the first
condition scored higher, from -1 to 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from shared.study.godspeed import SCALES, Answers, cronbach_alpha


@dataclass(frozen=True)
class PairedTest:
    """Wilcoxon signed-rank test of ``first`` against ``second`` over ``n`` participants."""

    first: str
    second: str
    n: int
    n_nonzero: int
    statistic_w: float
    p_value: float
    rank_biserial: float

    def as_dict(self) -> dict:
        return {"first": self.first, "second": self.second, "n": self.n, "n_nonzero": self.n_nonzero,
                "W": self.statistic_w, "p": self.p_value, "rank_biserial": self.rank_biserial}


def rank_biserial(differences: np.ndarray) -> float:
    """Matched-pairs rank-biserial correlation of paired differences (zeros dropped)."""
    nonzero = differences[differences != 0]
    if nonzero.size == 0:
        return float("nan")
    ranks = stats.rankdata(np.abs(nonzero))
    positive, negative = ranks[nonzero > 0].sum(), ranks[nonzero < 0].sum()
    return float((positive - negative) / (positive + negative))


def wilcoxon_test(first: str, second: str, a: np.ndarray, b: np.ndarray) -> PairedTest:
    """Two-sided Wilcoxon signed-rank test of paired ``a`` - ``b`` (NaN where undefined)."""
    differences = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    nonzero = int(np.count_nonzero(differences))
    if nonzero == 0:
        w, p = float("nan"), float("nan")
    else:
        result = stats.wilcoxon(a, b, zero_method="wilcox", alternative="two-sided")
        w, p = float(result.statistic), float(result.pvalue)
    return PairedTest(first, second, int(differences.size), nonzero, w, p, rank_biserial(differences))


def describe(scores: np.ndarray) -> dict:
    """Median, quartiles and IQR (linear interpolation between order statistics)."""
    q1, median, q3 = np.percentile(scores, [25, 50, 75])
    return {"n": int(scores.size), "median": float(median), "q1": float(q1), "q3": float(q3),
            "iqr": float(q3 - q1)}


def analyse_answers(answers: Answers, conditions: Sequence[str]) -> dict:
    """Per scale: alpha over every questionnaire, score quartiles per condition, and the
    paired test of the first condition against each other one."""
    conditions_seen = np.array(answers.conditions)
    report: dict[str, dict] = {}
    for scale in SCALES:
        scores = answers.scores(scale)
        entry: dict = {
            "cronbach_alpha": cronbach_alpha(answers.scale_items(scale)),
            "conditions": {c: describe(scores[conditions_seen == c]) for c in conditions
                           if np.any(conditions_seen == c)},
            "tests": [],
        }
        first = conditions[0]
        for second in conditions[1:]:
            _, a, b = answers.paired(scale, first, second)
            if a.size:
                entry["tests"].append(wilcoxon_test(first, second, a, b).as_dict())
        report[scale] = entry
    return report


def summarise_trials(rows: Sequence[dict]) -> dict:
    """Per condition: trials, succeeded, dropped, timed out, success rate, median duration."""
    summary: dict[str, dict] = {}
    for condition in dict.fromkeys(row["condition"] for row in rows):
        mine = [row for row in rows if row["condition"] == condition]
        durations = [float(row["duration_s"]) for row in mine if row.get("duration_s") not in (None, "")]
        outcomes = [row["outcome"] for row in mine]
        summary[condition] = {
            "trials": len(mine),
            "succeeded": outcomes.count("succeeded"),
            "dropped": outcomes.count("dropped"),
            "timed_out": outcomes.count("timed_out"),
            "no_end": outcomes.count("no_end"),
            "success_rate": outcomes.count("succeeded") / len(mine),
            "duration_s_median": float(np.median(durations)) if durations else float("nan"),
        }
    return summary
