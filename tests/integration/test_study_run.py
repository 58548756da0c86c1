"""``handover study run`` against the simulated cell: real processes over Zenoh on loopback.

Both planners run in one cell; each trial's ``handover_start`` names the controller
the plan chose, and only that one may steer (shared/stages/planning.py).
"""

from __future__ import annotations

import csv
import json

import pytest

from shared.contract import HandoverEnd, HandoverStart, HandsPlan, decode_for_key
from shared.recording.mcap_log import read_samples
from shared.stages.base import EVENT_INPUT
from shared.study.plan import make_plan, write_plan

pytestmark = [pytest.mark.integration, pytest.mark.slow]
OBJECT = "book"
# Zenoh orders messages per key, not across keys: a mocap frame sent after the start
# can reach a planner before the start does, and the planner that steered the previous
# trial answers it. How many frames that is depends on how busy the machine is (8 at
# 120 Hz on 2 slow cores), so what is bounded is the time, and that such a plan was
# computed before its planner saw the start: its ``inputs`` do not name this start.
SWITCH_S = 0.25


def _wait_for(cell, names: list[str]) -> None:
    from shared.bus import BusConfig, open_client_session
    from services.cli.demo.cell import wait_for_services

    session = open_client_session(BusConfig(connect=(cell.endpoint,), cell=cell.cell))
    try:
        wait_for_services(session, cell.cell, names, timeout_s=120.0)
    finally:
        session.close()


def test_two_participants_run_recorded_with_the_planned_controllers(cell, tmp_path):
    plan = make_plan(2, objects=(OBJECT,), seed=0)
    plan_path = write_plan(plan, tmp_path / "plan.csv")
    for name in ("mocap", "hsmm", "baseline", "grip", "ik"):
        cell.service(name, *(["--receiver-height", "1.75"] if name == "mocap" else []))
    _wait_for(cell, ["mocap", "hsmm", "baseline", "grip", "ik"])
    cell.service("sim", "--await-trials", "--objects", OBJECT)
    _wait_for(cell, ["sim"])
    out = tmp_path / "run"
    # as a session goes: a block, the questionnaire, the next block; the logs gather every run
    for selection in (["--participant", "P01", "--block", "1"], ["--block", "2"], ["--participant", "P02", "--block", "1"]):
        result = cell.cli("study", "run", "--plan", str(plan_path), "--out", str(out), "--json", *selection,
                          timeout_s=300)
        assert result.returncode == 0, result.stderr[-3000:]
        summary = json.loads(result.stdout)
        assert summary["trials"] == summary["planned"] == (2 if selection[0] == "--block" else 1), selection

    orders = set()
    for participant in plan.participants:
        with (out / participant / "trials.csv").open() as stream:
            rows = list(csv.DictReader(stream))
        logged = json.loads((out / participant / "trials.json").read_text())
        assert [(r["trial_id"], r["outcome"]) for r in logged] == [(r["trial_id"], r["outcome"]) for r in rows]
        planned = plan.of(participant)
        assert [(r["trial"], r["condition"], r["object"]) for r in rows] == [
            (str(t.trial), t.condition, t.object) for t in planned]
        orders.add(tuple(r["condition"] for r in rows))
        for row in rows:
            assert row["outcome"] == "succeeded", row
            assert float(row["duration_s"]) > 0 and float(row["start_wait_s"]) >= 0
            other = "baseline" if row["condition"] == "hsmm" else "hsmm"
            assert int(row[f"plans_{row['condition']}"]) > 10, row
            # what the runner counted for the other planner is among the recording's late plans
            assert int(row[f"plans_{other}"]) <= _late_plans(row), row
    assert orders == {("hsmm", "baseline"), ("baseline", "hsmm")}  # the switch went both ways


def _late_plans(row: dict) -> int:
    """Check the trial's MCAP: it holds its start and end, and, once the start is out, plans
    of its controller alone, but for the other planner's answers to frames that reached it
    before the start did (within SWITCH_S of the start, and computed before that planner
    restarted on it). Returns how many of those there were."""
    start = end = None
    own = 0
    late = []
    for sample in read_samples(row["recording"]):
        message = decode_for_key(sample.key, sample.data)
        if isinstance(message, HandoverStart) and message.detail.trial == row["trial_id"]:
            start = message
            assert message.detail.controller == row["condition"] and message.detail.object == OBJECT
        elif isinstance(message, HandoverEnd) and start is not None:
            end = message
        elif isinstance(message, HandsPlan) and start is not None and end is None and message.origin >= start.stamp:
            if message.controller == row["condition"]:
                own += 1
            else:
                late.append(message)
    assert start is not None and end is not None, row["recording"]
    assert end.detail.outcome == row["outcome"]
    assert own > 10, row["recording"]
    # a planner that has seen this start and still steers would be a real fault
    assert all((plan.inputs or {}).get(EVENT_INPUT) != start.seq for plan in late), late
    assert all(plan.origin - start.stamp <= SWITCH_S for plan in late), [p.origin - start.stamp for p in late]
    return len(late)
