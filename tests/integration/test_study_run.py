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
from shared.study.plan import make_plan, write_plan

pytestmark = [pytest.mark.integration, pytest.mark.slow]
OBJECT = "book"
# Zenoh orders messages per key, not across keys: a mocap frame sent after the start
# can reach a planner before the start does, and the planner that steered the previous
# trial answers it. That happens within a couple of 50 Hz frames of the start.
SWITCH_S = 0.25
MAX_LATE_PLANS = 3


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
            # the other planner may answer a frame or two that reach it before the start does
            assert int(row[f"plans_{other}"]) <= MAX_LATE_PLANS, row
            _check_recording(row)
    assert orders == {("hsmm", "baseline"), ("baseline", "hsmm")}  # the switch went both ways


def _check_recording(row: dict) -> None:
    """The trial's MCAP holds its start and end, and plans of its controller alone once
    the switch has reached the planners (within SWITCH_S of the start)."""
    start = end = None
    controllers = set()
    late = []
    for sample in read_samples(row["recording"]):
        message = decode_for_key(sample.key, sample.data)
        if isinstance(message, HandoverStart) and message.detail.trial == row["trial_id"]:
            start = message
            assert message.detail.controller == row["condition"] and message.detail.object == OBJECT
        elif isinstance(message, HandoverEnd) and start is not None:
            end = message
        elif isinstance(message, HandsPlan) and start is not None and end is None and message.origin >= start.stamp:
            if message.origin - start.stamp > SWITCH_S:
                controllers.add(message.controller)
            elif message.controller != row["condition"]:
                late.append(message.origin - start.stamp)
    assert start is not None and end is not None, row["recording"]
    assert end.detail.outcome == row["outcome"]
    assert controllers == {row["condition"]}
    assert len(late) <= MAX_LATE_PLANS, late
