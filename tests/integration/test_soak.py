"""The short soak (about a minute): random faults, and the robot stays safe and recovers.

The full one is ``bench/bench_soak.py`` (10 minutes, results in bench/results/soak.json).
"""

from __future__ import annotations

import pytest

from services.cli.demo.soak import run_soak

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def test_a_minute_of_random_faults(tmp_path):
    results = run_soak(60.0, tmp_path, seed=1, gap_s=(2.0, 4.0))
    summary = {k: v for k, v in results.items() if k != "faults"}
    print(f"\nsoak: {summary}")
    assert results["faults_injected"] >= 4, summary
    assert all(count >= 1 for count in results["faults_by_kind"].values()), summary
    assert results["commands_outside_limits"] == 0, summary
    assert results["faults_not_recovered"] == 0, results["faults"]
    assert results["dropped"] == 0, summary
    assert results["handovers_ended"] >= 1, summary
    assert set(results["services_alive_at_end"]) == {"mocap", "hsmm", "grip", "ik", "sim", "recorder"}, summary
