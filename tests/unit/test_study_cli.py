"""``handover study plan`` and ``analyse`` as a user runs them (no bus needed)."""

from __future__ import annotations

import csv
import json

from tests.conftest import run_cli
from tests.unit.test_study_godspeed import answer_rows, write_answers


def test_plan_writes_a_balanced_csv(tmp_path) -> None:
    out = tmp_path / "plan.csv"
    result = run_cli("study", "plan", "--participants", "6", "--objects", "clothes,book,stool", "--seed", "2",
                     "--out", str(out), "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout) == {"plan": str(out), "participants": 6, "trials": 36, "balanced": True,
                                         "participants_per_cycle": 6}
    with out.open() as stream:
        assert len(list(csv.DictReader(stream))) == 36


def test_plan_refuses_an_unknown_object(tmp_path) -> None:
    result = run_cli("study", "plan", "--participants", "2", "--objects", "piano", "--out", str(tmp_path / "p.csv"))
    assert result.returncode == 2 and "piano" in result.stderr and not (tmp_path / "p.csv").exists()


def test_analyse_writes_report_and_plot(tmp_path) -> None:
    answers = tmp_path / "answers.csv"
    write_answers(answers, answer_rows())
    trials = tmp_path / "trials.csv"
    trials.write_text("participant,condition,outcome,duration_s\nP01,hsmm,succeeded,2.5\nP01,baseline,dropped,4.0\n"
                      "P02,hsmm,succeeded,3.5\n")
    result = run_cli("study", "analyse", "--answers", str(answers), "--trials", str(trials),
                     "--out", str(tmp_path / "report"), "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["scales"]["likeability"]["conditions"]["hsmm"]["median"] == 4.0
    assert report["trials"]["hsmm"] == {"trials": 2, "succeeded": 2, "dropped": 0, "timed_out": 0, "no_end": 0,
                                        "success_rate": 1.0, "duration_s_median": 3.0}
    assert json.loads((tmp_path / "report" / "report.json").read_text()) == report
    assert (tmp_path / "report" / "godspeed.png").stat().st_size > 10_000


def test_analyse_of_a_bad_file_says_why_and_writes_nothing(tmp_path) -> None:
    rows = answer_rows()
    rows[5]["intelligence_4"] = 0
    answers = tmp_path / "answers.csv"
    write_answers(answers, rows)
    before = answers.read_bytes()
    result = run_cli("study", "analyse", "--answers", str(answers), "--out", str(tmp_path / "report"))
    assert result.returncode == 2
    assert "line 7: intelligence_4=0 is outside 1..5" in result.stderr
    assert not (tmp_path / "report").exists() and answers.read_bytes() == before
