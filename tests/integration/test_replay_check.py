"""A recorded demo is a regression test: checked offline exactly, and live through running services."""

from __future__ import annotations

import json

import pytest

from shared.planning.limits import DEFAULT_MAX_LEAD_M
from shared.recording.check import check_recording
from shared.recording.reading import load_recording
from tests.conftest import run_cli
from tests.unit.test_check import HSMM

pytestmark = pytest.mark.integration


@pytest.mark.slow
def test_a_recorded_demo_handover_checks_exactly(tmp_path):
    recording = tmp_path / "demo.mcap"
    result = run_cli("demo", "--handovers", "1", "--objects", "book", "--receiver-height", "1.8",
                     "--record", str(recording), "--out", str(tmp_path / "run"), "--json", timeout_s=300)
    assert result.returncode == 0, result.stderr[-3000:]
    metadata = load_recording(recording).metadata
    assert {"handover/recording", "config/hsmm", "config/grip", "config/ik"} <= set(metadata)
    report = check_recording(recording)
    assert report.ok, report.as_dict()
    assert report.problems == []
    assert {stage.service for stage in report.stages} == {"hsmm", "grip", "ik"}
    for stage in report.stages:
        assert stage.stats.compared > 20 and stage.stats.max == 0.0, stage.as_dict()


def test_live_replay_of_a_golden_through_running_services(cell, tmp_path):
    for service in ("hsmm", "grip", "ik"):
        cell.service(service)
    live = tmp_path / "live.mcap"
    # 0.5 rad: after the release the arms retreat at speed, and bus timing can move the
    # release by a few cycles; the exact verdict below is the one timing cannot excuse
    result = cell.cli("replay", str(HSMM), "--sources-only", "--check", "--json", "--tolerance", "0.5",
                      "--live-out", str(live), timeout_s=180)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    report = json.loads(result.stdout)
    assert report["exact"]["ok"] and report["exact"]["checked"] > 300
    for topic, stage in report["stages"].items():
        assert stage["missing"] <= 0.05 * stage["recorded"], (topic, stage)
    # Same frames, paired with a state a cycle or two apart: each plan integrates its own
    # predictions and stays within the plan lead of the hands it saw, so two runs can differ
    # by up to twice the lead (measured: p99 0.08 m at the 5 cm lead).
    for topic in ("plan/hands", "plan/grip"):
        assert report["stages"][topic]["p99"] < 2 * DEFAULT_MAX_LEAD_M, report["stages"][topic]
    assert {"config/hsmm", "config/grip", "config/ik"} <= set(load_recording(live).metadata)
