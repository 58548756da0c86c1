"""The planner, grip and ik in one process (``services.chain``): the same stages, the same
keys and the same results as three processes, with each stage still visible on its own."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest

from shared.bus import BusConfig, Node
from shared.contract import GripPlan, RobotCommand
from tests.conftest import REPO, run_cli
from tests.integration.test_latency_trace import feeding_hand_plans

pytestmark = pytest.mark.integration


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["hsmm", "baseline"])
def test_a_chained_cell_hands_over_and_its_recording_checks_stage_by_stage(tmp_path, controller):
    recording = tmp_path / "chain.mcap"
    result = run_cli("demo", "--chain", "--controller", controller, "--handovers", "2", "--objects", "clothes,book",
                     "--record", str(recording), "--out", str(tmp_path), "--json", timeout_s=400)
    assert result.returncode == 0, result.stderr[-3000:]
    summary = json.loads(result.stdout)
    assert summary["succeeded"] == 2 and summary["dropped"] == 0, summary["per_handover"]
    assert list(summary["latency_per_stage"]) == [controller, "grip", "ik"]
    for stage in summary["latency_per_stage"].values():  # each stage's row spans its own step
        assert stage["count"] > 100 and 0.0 <= stage["stage_ms"]["p50"] < stage["since_origin_ms"]["p50"]
    assert summary["exit_codes"].get("chain") == 0 and "grip" not in summary["exit_codes"], summary["exit_codes"]
    # each stage answered the recorder's provenance query, and what it computed is what a
    # stage rebuilt from that configuration computes from the recorded inputs
    check = run_cli("check", str(recording), "--json", timeout_s=300)
    assert check.returncode == 0, check.stdout[-2000:] + check.stderr[-2000:]
    report = json.loads(check.stdout)
    assert report["ok"] and {stage["service"] for stage in report["stages"]} == {controller, "grip", "ik"}
    assert all(stage["checked"] > 100 for stage in report["stages"]), report["stages"]


def test_a_chain_shows_each_stage_and_hands_plans_on_without_the_bus(cell):
    chain = cell.service("chain", "--stages", "grip,ik")
    config = BusConfig(cell=cell.cell, connect=(cell.endpoint,))
    commands: list[RobotCommand] = []
    grip_plans: list[GripPlan] = []
    with Node("probe", config) as node:
        node.subscribe(RobotCommand)
        node.subscribe(GripPlan)
        with feeding_hand_plans(node, ["chain", "grip", "ik"]):
            deadline = time.monotonic() + 30.0
            while len(commands) < 10 and time.monotonic() < deadline:
                received = node.receive(timeout_s=0.2)
                if received is not None:
                    (commands if isinstance(received.message, RobotCommand) else grip_plans).append(received.message)
            listing = cell.cli("list", "--json", "--wait", "1.5")
    assert len(commands) == 10, f"{len(commands)} commands within 30 s"
    assert grip_plans, "the grip plans are still published for everyone else"
    published = {plan.seq: plan for plan in grip_plans}
    for command in commands:
        assert [row[0] for row in command.trace] == ["grip", "ik"]
        stamps = [command.origin] + [t for row in command.trace for t in row[1:]]
        assert stamps == sorted(stamps)
        plan = published.get(command.inputs[GripPlan.TOPIC])
        if plan is not None:  # the command was computed from the very plan the bus carried
            assert command.trace[0] == plan.trace[-1] and command.origin == plan.origin
    assert listing.returncode == 0, listing.stderr
    services = json.loads(listing.stdout)["services"]
    assert {"chain", "grip", "ik"} <= set(services)
    assert services["grip"]["published"] > 5 and services["ik"]["published"] > 5
    assert services["ik"]["received"] >= services["ik"]["published"]  # handed over, counted as ik's
    assert services["chain"]["received"] > services["ik"]["published"]  # the bus's inputs: state and hand plans
    assert chain.poll() is None


@pytest.mark.parametrize(("stages", "message"), [
    ("ik,grip", "list the stages in the order data flows"),
    ("hsmm,baseline", "both publish plan/hands"),
    ("grip,sim", "no stage for service 'sim'"),
    (",", "names no stage"),
])
def test_a_chain_that_cannot_flow_is_refused_with_the_reason(stages, message):
    result = subprocess.run([sys.executable, "-m", "services.chain", "--stages", stages, "--connect",
                             "tcp/127.0.0.1:9"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and message in result.stderr, result.stderr
