"""The robot's physical hands, cut per handover from a trace, give the human-likeness measures."""

import numpy as np
import pytest

from shared.contract import HandoverEnd, HandoverStart, ReceiverHands, RobotState
from shared.data.motion import min_jerk
from shared.learning.likeness import HumanReference
from shared.monitoring.monitor import Seen, Trace
from shared.monitoring.summary import summarize
from shared.monitoring.tracks import handover_tracks

RATE_HZ = 120.0
REACH_M, REACH_S = 0.3, 1.0  # the robot's hands: a minimum-jerk reach of 0.3 m in 1 s along x
RECEIVER_M = 0.2  # the receiver's hands close 0.2 m meanwhile


def _start(stamp_s: float, index: int) -> Seen:
    detail = {"index": index, "object": "book", "grip_width_m": 0.4, "shape": "box", "depth_m": 0.17,
              "width_m": 0.24, "height_m": 0.04}
    return Seen(stamp_s, HandoverStart(detail=detail, stamp=stamp_s, origin=stamp_s))


def _end(stamp_s: float, index: int) -> Seen:
    detail = {"index": index, "object": "book", "outcome": "succeeded", "succeeded": True, "dropped": False,
              "duration_s": 2.0, "robot_hold_width_error_max_m": 0.0, "robot_hold_width_error_mean_m": 0.0,
              "hand_speed_max_mps": 0.5}
    return Seen(stamp_s, HandoverEnd(detail=detail, stamp=stamp_s, origin=stamp_s))


def _handover(trace: Trace, t0_s: float, index: int, rng: np.random.Generator, slowdown: float | None = None) -> None:
    """One handover: reach in REACH_S, the receiver takes hold at REACH_S, the robot lets go
    0.3 s later and backs off fast (which must not count as holding speed). With
    ``slowdown`` a simulator runs it that many times slower than real time: the states
    carry the simulated time, every stamp is that much further apart."""
    stretch = slowdown or 1.0
    trace.messages["HandoverStart"].append(_start(t0_s, index))
    for k in range(int(2.0 * RATE_HZ)):
        t_s = k / RATE_HZ + rng.uniform(-0.002, 0.002)  # bus jitter in the stamps
        s = float(min_jerk(np.array([t_s / REACH_S]))[0])
        back_m = max(0.0, t_s - REACH_S - 0.3) * 1.0
        x_m = 0.3 + REACH_M * s - back_m
        holds_robot, holds_receiver = t_s <= REACH_S + 0.3, t_s >= REACH_S
        stamp_s = t0_s + stretch * t_s
        sim_time_s = None if slowdown is None else 3.0 * index + t_s
        trace.messages["RobotState"].append(Seen(stamp_s, RobotState(sim_time_s=sim_time_s,
            q=[0.0] * 14, hands={"left": [x_m, 0.2, 1.0], "right": [x_m, -0.2, 1.0]}, gripper=[0.0, 0.0],
            object={"position": [x_m, 0.0, 1.0], "quat_wxyz": [1.0, 0.0, 0.0, 0.0]},
            held_by_robot=[holds_robot] * 2, held_by_receiver=[holds_receiver] * 2, stamp=stamp_s, origin=stamp_s)))
        r_x = 1.0 - RECEIVER_M * s
        trace.messages["ReceiverHands"].append(Seen(stamp_s, ReceiverHands(
            left=[r_x, -0.2, 0.9], right=[r_x, 0.2, 0.9], height_m=1.8, stamp=stamp_s + 0.001,
            origin=stamp_s + 0.001)))
    trace.messages["HandoverEnd"].append(_end(t0_s + stretch * 2.0, index))


@pytest.fixture
def trace() -> Trace:
    trace, rng = Trace(), np.random.default_rng(0)
    for index in range(2):
        _handover(trace, 100.0 + 3.0 * index, index, rng)
    return trace


def test_tracks_follow_the_events_and_the_holding_flags(trace: Trace) -> None:
    tracks = handover_tracks(trace)
    assert len(tracks) == 2
    for index, track in enumerate(tracks):
        t0_s = 100.0 + 3.0 * index  # samples before the start's stamp belong to no handover
        assert track.time_s[0] >= t0_s and track.time_s[-1] <= t0_s + 2.0
        assert track.time_s[track.transfer_index] - t0_s == pytest.approx(REACH_S, abs=0.011)
        assert track.time_s[track.release_index] - t0_s == pytest.approx(REACH_S + 0.3, abs=0.011)


def test_summary_compares_the_robot_with_the_human_reference(trace: Trace) -> None:
    reference = HumanReference(peak_speed_mps=0.5625, reach_duration_s=1.25, giver_share=0.5, receiver_peak_speed_mps=0.375,
                               transfer_height_ratio=0.25, transfer_height_median_m=0.9, giver_height_m=2.2,
                               n_demonstrations=2, pairs=("P07_P08",))
    likeness = summarize(trace, requested=2, controller="hsmm", recording=None, reference=reference)["human_likeness"]
    assert likeness["n_handovers"] == 2 and likeness["skipped"] == 0
    # a minimum-jerk reach peaks at 1.875 D / T = 0.5625 m/s: ratio 1 (the fast retreat after release is not counted)
    assert likeness["peak_speed_ratio"] == pytest.approx(1.0, abs=0.03)
    assert likeness["reach_duration_ratio"] == pytest.approx(REACH_S / 1.25, abs=0.02)
    assert likeness["giver_share"] == pytest.approx(REACH_M / (REACH_M + RECEIVER_M), abs=0.01)
    assert likeness["receiver_peak_speed_ratio"] == pytest.approx(1.0, abs=0.03)  # 1.875 x 0.2 m / 1 s
    # the receiver is 1.8 m tall: the law says 0.25 * (2.2 + 1.8) = 1.0 m; the robot hands it over at 1.0 m
    assert likeness["transfer_height_error_m"] == pytest.approx(0.0, abs=1e-6)


def test_a_simulator_behind_real_time_is_measured_on_its_own_clock() -> None:
    """At half real time every stamp is twice as far apart, but the states' simulated time
    says how fast the robot moved: the same ratios as in real time, the receiver's frames
    (stamped by the wall clock) carried onto that clock too."""
    slow, rng = Trace(), np.random.default_rng(0)
    for index in range(2):
        _handover(slow, 100.0 + 6.0 * index, index, rng, slowdown=2.0)
    tracks = handover_tracks(slow)
    assert len(tracks) == 2
    assert tracks[1].time_s[0] == pytest.approx(3.0, abs=0.02)  # simulated seconds (the stamps are near 106)
    assert tracks[1].time_s[tracks[1].transfer_index] - tracks[1].time_s[0] == pytest.approx(REACH_S, abs=0.011)
    from shared.learning.likeness import giver_share, peak_speed_mps, receiver_peak_speed_mps

    for track in tracks:
        assert peak_speed_mps(track) == pytest.approx(1.875 * REACH_M / REACH_S, rel=0.03)
        assert receiver_peak_speed_mps(track) == pytest.approx(1.875 * RECEIVER_M / REACH_S, rel=0.03)
        assert giver_share(track) == pytest.approx(REACH_M / (REACH_M + RECEIVER_M), abs=0.01)


def test_a_handover_seen_too_briefly_gives_no_track() -> None:
    trace = Trace()
    trace.messages["HandoverStart"].append(_start(0.0, 0))
    trace.messages["HandoverEnd"].append(_end(0.05, 0))
    assert handover_tracks(trace) == []


def test_the_previous_persons_last_frames_are_not_this_ones_reach(trace: Trace) -> None:
    """At a handover start the varied receiver is a new person; the old one's last frames,
    still carrying the last object 30 cm away, arrive just after the start."""
    clean = handover_tracks(trace)
    start_s = 103.0
    for k, stamp_s in enumerate((start_s - 0.2, start_s + 0.001, start_s + 0.006)):
        trace.messages["ReceiverHands"].append(Seen(stamp_s, ReceiverHands(
            left=[0.75, -0.1, 1.1], right=[0.75, 0.1, 1.1], height_m=1.6, stand=(0.9, 0.0), stamp=stamp_s,
            origin=stamp_s)))
    trace.messages["ReceiverHands"].sort(key=lambda seen: seen.message.stamp)
    tracks = handover_tracks(trace)
    assert tracks[1].time_s[0] > start_s + 0.006  # from the new person's first frame
    assert tracks[1].receiver_height_m == 1.8
    np.testing.assert_allclose(tracks[1].receiver_left[0], clean[1].receiver_left[1], atol=0.002)
    from shared.learning.likeness import giver_share, receiver_peak_speed_mps

    assert giver_share(tracks[1]) == pytest.approx(giver_share(clean[1]), abs=0.01)
    assert receiver_peak_speed_mps(tracks[1]) == pytest.approx(receiver_peak_speed_mps(clean[1]), rel=0.05)
