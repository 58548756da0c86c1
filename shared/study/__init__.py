"""The user study: counterbalanced plans, Godspeed answers and their analysis, trial logs.

Pure and bus-free except :mod:`shared.study.runner`, which drives a cell (import it
directly; it is not re-exported so the rest loads without Zenoh).
"""

from shared.study.analysis import PairedTest, analyse_answers, rank_biserial, summarise_trials, wilcoxon_test
from shared.study.godspeed import COLUMNS, SCALES, Answers, cronbach_alpha, read_answers
from shared.study.errors import StudyError
from shared.study.plan import StudyPlan, Trial, balanced_latin_square, make_plan, read_plan, write_plan
from shared.study.trial_log import TrialRecord, read_trial_logs, write_trial_log

__all__ = [
    "COLUMNS",
    "SCALES",
    "Answers",
    "PairedTest",
    "StudyError",
    "StudyPlan",
    "Trial",
    "TrialRecord",
    "analyse_answers",
    "balanced_latin_square",
    "cronbach_alpha",
    "make_plan",
    "rank_biserial",
    "read_answers",
    "read_plan",
    "read_trial_logs",
    "summarise_trials",
    "wilcoxon_test",
    "write_plan",
    "write_trial_log",
]
