"""The demo's summary is computed from what was seen, in the units it claims."""

import numpy as np
import pytest

from shared.contract import GripPlan, HandoverEnd
from shared.monitoring.monitor import Seen, Trace
from shared.monitoring.summary import summarize


def _end(index: int, outcome: str, max_m: float, mean_m: float, speed_mps: float = 0.3) -> Seen:
    detail = {"index": index, "object": "book", "outcome": outcome, "succeeded": outcome == "succeeded",
              "dropped": outcome == "dropped", "duration_s": 3.0,
              "robot_hold_width_error_max_m": max_m, "robot_hold_width_error_mean_m": mean_m,
              "hand_speed_max_mps": speed_mps}
    return Seen(0.0, HandoverEnd(detail=detail))


def test_summary_counts_outcomes_and_converts_units():
    trace = Trace()
    trace.messages["HandoverEnd"] = [
        _end(0, "succeeded", 0.0004, 0.0001),
        _end(1, "dropped", 0.002, 0.001),
        _end(2, "timed_out", 0.0001, 0.0001, speed_mps=0.0),
    ]
    trace.messages["GripPlan"] = [
        Seen(0.0, GripPlan(left=[0, 0.1, 1], right=[0, -0.1, 1], grip=[0, 0.2, 0], status="qp", width_error_m=2e-6))
    ]
    trace.latencies_s.extend([0.010, 0.020, 0.030, 0.040])
    trace.stats["ik"] = {"dropped_invalid": 2}
    summary = summarize(trace, requested=3, controller="hsmm", recording=None)
    assert (summary["handovers"], summary["succeeded"], summary["dropped"], summary["timed_out"]) == (3, 1, 1, 1)
    assert summary["grip_width_err_mm"] == {"max": pytest.approx(2.0), "mean": pytest.approx(0.4)}
    assert summary["planned_grip_width_err_mm"]["max"] == pytest.approx(0.002)
    assert summary["latency_ms"]["p50"] == pytest.approx(25.0)
    assert summary["hand_speed_max_mps"] == {"max": pytest.approx(0.3), "mean": pytest.approx(0.2)}
    assert summary["per_service"] == {"ik": {"dropped_invalid": 2}}
    assert summary["sim_real_time_factor"] is None  # no sim in this cell (a franka driver, say)


def test_summary_says_how_much_of_real_time_the_sim_kept():
    trace = Trace()
    trace.stats["sim"] = {"overruns": 469, "real_time_permille": 654}
    assert summarize(trace, requested=1, controller="hsmm", recording=None)["sim_real_time_factor"] == 0.654


def test_summary_of_a_run_that_saw_nothing_has_nulls_not_zeros():
    summary = summarize(Trace(), requested=2, controller="baseline", recording="x.mcap")
    assert summary["handovers"] == 0
    assert summary["grip_width_err_mm"] == {"max": None, "mean": None}
    assert summary["latency_ms"] == {"p50": None, "p99": None}


def test_report_speeds_use_message_stamps_and_skip_handover_resets():
    from shared.contract import ReceiverHands
    from shared.monitoring.report import _speeds_mps

    def frame(stamp_s: float, x_m: float, received_s: float) -> Seen:
        return Seen(received_s, ReceiverHands(left=[x_m, 0, 1], right=[x_m, 0.3, 1], stamp=stamp_s, origin=stamp_s))

    # arrival times jitter; speed is by the stamps. A reset (x jumps 1 m) follows a handover start at 10.25.
    samples = [frame(0.0, 0.00, 10.00), frame(0.1, 0.01, 10.13), frame(0.2, 0.02, 10.21), frame(0.3, 1.02, 10.30)]
    index, speed = _speeds_mps(samples, lambda m: m.left, breaks_s=[10.25])
    assert list(index) == [1, 2]
    np.testing.assert_allclose(speed, [0.1, 0.1])


def _printed(capsys, **summary_fields) -> str:
    from services.cli.demo.command import _print_table

    likeness = {"peak_speed_ratio": 0.9, "reach_duration_ratio": 0.8, "giver_share": 0.4, "giver_share_human": 0.43,
                "transfer_height_error_m": 0.0, "receiver_peak_speed_ratio": 1.0, "n_handovers": 1}
    _print_table({"per_handover": [], "human_likeness": likeness, "replay": None, "latency_ms": {"p50": 5, "p99": 9},
                  "succeeded": 1, "handovers": 1, "dropped": 0, "controller": "hsmm", "run_folder": "runs/x",
                  "report": None, "recording": None, **summary_fields})
    return capsys.readouterr().out


def test_a_slow_simulator_is_the_machines_pace_only_against_a_wall_clock_receiver(capsys):
    from services.cli.demo.command import _mocap_clock
    from shared.config import load_config

    assert _mocap_clock(load_config(None)) == "sim"  # the default: the person on the simulator's clock
    assert _mocap_clock(load_config(overrides=["mocap.clock=wall"])) == "wall"
    assert _mocap_clock(load_config(overrides=["mocap.source=natnet"])) == "wall"  # a live person
    from services.mocap.sources import MocapConfig
    from shared.errors import ConfigError

    with pytest.raises(ConfigError, match="wall-clock time"):
        MocapConfig(source="natnet", clock="sim")
    with pytest.raises(ConfigError, match="valid: sim, wall"):
        MocapConfig(clock="robot")
    assert "2.0x faster" in _printed(capsys, sim_real_time_factor=0.5, mocap_clock="wall")
    on_its_clock = _printed(capsys, sim_real_time_factor=0.5, mocap_clock="sim")
    assert "faster" not in on_its_clock and "both moved on its clock" in on_its_clock
    assert "real time" not in _printed(capsys, sim_real_time_factor=0.95, mocap_clock="wall")
