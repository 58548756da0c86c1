"""Human-likeness quantities on synthetic handovers whose answers are known analytically.

The giver's hand centre makes one straight minimum-jerk reach of length D in duration T
(peak speed 1.875 D / T at mid-reach), the receiver's a straight reach of length R ending at
the same moment, the transfer; the giver holds a while, lets go, then retreats fast.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from shared.data import Demonstration
from shared.learning.features import holding_offset
from shared.learning.likeness import (
    HandoverTrack,
    HumanReference,
    giver_share,
    hand_speeds,
    human_likeness,
    path_metrics,
    peak_speed_mps,
    reach_duration_s,
    receiver_peak_speed_mps,
    transfer_height_m,
)

RATE_HZ = 120.0
START_S = 0.2
HOLD_S = 0.4
DIRECTION = np.array([0.8, 0.0, 0.6])  # unit vector in the x-z plane: forward and up
HALF_WIDTH = np.array([0.0, 0.15, 0.0])
STATURE_PER_HAND_HEIGHT = 2.0  # the planted receivers are twice as tall as their hands start


def _min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _hands(time_s: np.ndarray, *, reach_m: float, reach_s: float, receiver_m: float = 0.3,
           giver_z_m: float = 0.9, receiver_z_m: float = 0.8) -> dict[str, np.ndarray]:
    """Giver and receiver hands: reaches ending together at START_S + reach_s, then a hold of
    HOLD_S, then the giver retreats back over 0.3 s (twice as fast as the reach or more)."""
    t = np.asarray(time_s)[:, None]
    end_s = START_S + reach_s
    reach = _min_jerk((t - START_S) / reach_s)
    retreat = _min_jerk((t - end_s - HOLD_S - 0.1) / 0.3)
    giver = np.array([0.2, 0.0, giver_z_m]) + (reach - retreat) * reach_m * DIRECTION
    receiver = np.array([1.3, 0.0, receiver_z_m]) - reach * np.array([receiver_m, 0.0, 0.0])
    return {"giver_left": giver + HALF_WIDTH, "giver_right": giver - HALF_WIDTH,
            "receiver_left": receiver - HALF_WIDTH, "receiver_right": receiver + HALF_WIDTH}


HOLDING_OFFSET = np.array([0.07, 0.0, 0.0])
"""Where a take's object sits relative to its giver's hand markers (as in data/demos)."""


def _robot_track(time_s: np.ndarray, *, reach_s: float = 1.0, transfers: bool = True, **kw: float) -> HandoverTrack:
    """Robot-style track: the receiver holds from the end of the reach, the robot until the
    end of the hold."""
    rel_s = time_s - time_s[0]
    end_s = START_S + reach_s
    return HandoverTrack.from_samples(
        time_s, **_hands(rel_s, reach_s=reach_s, **{"reach_m": 0.4, **kw}),
        giver_holds=rel_s <= end_s + HOLD_S, receiver_holds=(rel_s >= end_s - 1e-9) & transfers,
        receiver_height_m=STATURE_PER_HAND_HEIGHT * kw.get("receiver_z_m", 0.8),
    )


def _uniform(duration_s: float, rate_hz: float = RATE_HZ) -> np.ndarray:
    return np.arange(0.0, duration_s, 1.0 / rate_hz)


def _jittered(duration_s: float, seed: int, offset_s: float = 100.0) -> np.ndarray:
    """Stamps at about RATE_HZ with +-3 ms bus jitter, on a clock that started long ago."""
    rng = np.random.default_rng(seed)
    base = _uniform(duration_s)
    return offset_s + base + rng.uniform(-0.003, 0.003, base.shape)


def _demo(name: str, *, reach_m: float = 0.4, reach_s: float = 1.0, receiver_z_m: float = 0.8,
          giver_z_m: float = 0.9, pair: tuple[str, str] = ("P01", "P02"), giver_height_m: float | None = 1.8,
          ) -> Demonstration:
    """A human take: transfer-labelled from the end of the reach to the end of the hold."""
    time_s = _uniform(START_S + reach_s + HOLD_S + 0.6)
    end_s = START_S + reach_s
    phase = np.where(time_s < end_s - 1e-9, 0, np.where(time_s <= end_s + HOLD_S, 1, 2))
    hands = _hands(time_s, reach_m=reach_m, reach_s=reach_s, receiver_z_m=receiver_z_m, giver_z_m=giver_z_m)
    held = 0.5 * (hands["giver_left"] + hands["giver_right"]) + HOLDING_OFFSET  # the object, ahead of the hands
    return Demonstration(name, pair[0], pair[1], "pot", time_s, object=held, phase=phase,
                         receiver_height_m=STATURE_PER_HAND_HEIGHT * receiver_z_m, giver_height_m=giver_height_m,
                         rate_hz=RATE_HZ, **hands)


@pytest.mark.parametrize(("reach_m", "reach_s"), [(0.4, 1.0), (0.3, 0.8), (0.6, 1.3)])
def test_peak_speed_of_a_minimum_jerk_reach(reach_m: float, reach_s: float) -> None:
    track = _robot_track(_uniform(3.0), reach_m=reach_m, reach_s=reach_s)
    assert peak_speed_mps(track) == pytest.approx(1.875 * reach_m / reach_s, rel=0.02)


def test_reach_duration_share_and_height_are_the_planted_ones() -> None:
    track = _robot_track(_uniform(3.0), reach_m=0.4, receiver_m=0.3)
    assert reach_duration_s(track) == pytest.approx(START_S + 1.0, abs=1.0 / RATE_HZ)
    assert giver_share(track) == pytest.approx(0.4 / (0.4 + 0.3), abs=1e-9)
    assert transfer_height_m(track) == pytest.approx(0.9 + 0.4 * DIRECTION[2], abs=1e-9)
    assert track.receiver_height_m == pytest.approx(1.6)
    assert receiver_peak_speed_mps(track) == pytest.approx(1.875 * 0.3 / 1.0, rel=0.02)  # the receiver's own reach


def test_speed_after_release_does_not_count() -> None:
    track = _robot_track(_uniform(3.0))
    speeds = hand_speeds(track)
    assert max(speeds.left_mps.max(), speeds.right_mps.max()) > 1.5 * peak_speed_mps(track)  # the fast retreat
    assert np.all(np.diff(speeds.time_s) == pytest.approx(0.01))


def test_marker_jitter_does_not_count_as_speed() -> None:
    time_s = _uniform(3.0)
    clean = _robot_track(time_s)
    rng = np.random.default_rng(7)
    noisy = HandoverTrack(time_s, *(getattr(clean, f) + rng.normal(0.0, 0.0004, (len(time_s), 3))
                                    for f in ("giver_left", "giver_right", "receiver_left", "receiver_right")),
                          transfer_index=clean.transfer_index, release_index=clean.release_index)
    assert peak_speed_mps(noisy) == pytest.approx(peak_speed_mps(clean), rel=0.05)
    # The same noise differentiated raw at 120 Hz would count: the smoothing is what removes it.
    held = slice(0, clean.release_index + 1)
    raw = np.linalg.norm(np.gradient(noisy.giver_left[held], time_s[held], axis=0), axis=1).max()
    assert raw > 1.05 * peak_speed_mps(clean)


def test_jittered_stamps_give_the_answers_of_uniform_ones() -> None:
    uniform, jittered = _robot_track(_uniform(3.0)), _robot_track(_jittered(3.0, seed=3))
    assert peak_speed_mps(jittered) == pytest.approx(peak_speed_mps(uniform), rel=0.005)
    assert reach_duration_s(jittered) == pytest.approx(reach_duration_s(uniform), abs=1.5 / RATE_HZ)
    assert giver_share(jittered) == pytest.approx(giver_share(uniform), abs=1e-3)
    assert transfer_height_m(jittered) == pytest.approx(transfer_height_m(uniform), abs=1e-4)


def test_a_human_giver_holds_from_the_start_to_the_end_of_transfer() -> None:
    demo = _demo("d#1")
    track = HandoverTrack.from_demonstration(demo)
    labelled = np.flatnonzero(demo.phase == 1)
    assert (track.transfer_index, track.release_index) == (labelled[0], labelled[-1])
    assert peak_speed_mps(track) == pytest.approx(1.875 * 0.4 / 1.0, rel=0.02)
    assert reach_duration_s(track) == pytest.approx(START_S + 1.0, abs=1.0 / RATE_HZ)


def test_track_rejects_bad_samples() -> None:
    time_s = _uniform(1.0)
    hands = _hands(time_s, reach_m=0.4, reach_s=0.5)
    with pytest.raises(ValueError, match="strictly increasing"):
        HandoverTrack(time_s[::-1], **hands, transfer_index=0, release_index=0)
    with pytest.raises(ValueError, match="giver_left must be finite"):
        HandoverTrack(time_s, **{**hands, "giver_left": hands["giver_left"][:-1]}, transfer_index=0, release_index=0)
    with pytest.raises(ValueError, match="transfer_index"):
        HandoverTrack(time_s, **hands, transfer_index=len(time_s), release_index=0)
    with pytest.raises(ValueError, match="giver_holds"):
        HandoverTrack.from_samples(time_s, **hands, giver_holds=np.ones(3, bool), receiver_holds=np.ones(len(time_s), bool))
    with pytest.raises(ValueError, match="too short"):
        hand_speeds(HandoverTrack(time_s[:10], **{k: v[:10] for k, v in hands.items()}, transfer_index=0, release_index=9))


def test_reference_recovers_a_planted_height_share_and_the_medians() -> None:
    receiver_z = np.linspace(0.70, 0.95, 6)
    giver_m = [1.6, 1.7, 1.8, 1.9, 1.95, 1.75]
    # Transfer height 0.29 x (giver + receiver stature), receiver stature h = 2 z: the giver
    # starts 0.4 * 0.6 below it and rises that much.
    demos = [_demo(f"d#{i}", receiver_z_m=z, giver_z_m=0.29 * (g + 2 * z) - 0.4 * DIRECTION[2], reach_s=s,
                   giver_height_m=g, pair=("P01", "P02") if i < 3 else ("P03", "P04"))
             for i, (z, g, s) in enumerate(zip(receiver_z, giver_m, [0.9, 1.0, 1.1, 1.0, 1.2, 0.8]))]
    ref = HumanReference.from_demonstrations(demos, giver_height_m=1.82)
    assert ref.transfer_height_ratio == pytest.approx(0.29, abs=1e-9)
    assert ref.transfer_height_for(1.95) == pytest.approx(0.29 * (1.82 + 1.95), abs=1e-9)
    assert HumanReference.from_demonstrations(demos).giver_height_m == pytest.approx(1.775)  # their median
    assert ref.reach_duration_s == pytest.approx(START_S + 1.0, abs=1.0 / RATE_HZ)
    assert ref.peak_speed_mps == pytest.approx(1.875 * 0.4 / 1.0, rel=0.02)
    assert ref.giver_share == pytest.approx(0.4 / 0.7, abs=1e-9)
    assert ref.receiver_peak_speed_mps == pytest.approx(1.875 * 0.3 / 1.0, rel=0.05)
    assert (ref.n_demonstrations, ref.pairs) == (6, ("P01_P02", "P03_P04"))


def test_without_statures_every_receiver_gets_the_median_height() -> None:
    demos = [_demo(f"d#{i}", giver_z_m=0.7 + 0.1 * i, giver_height_m=None if i == 1 else 1.8) for i in range(3)]
    ref = HumanReference.from_demonstrations(demos)
    assert (ref.transfer_height_ratio, ref.giver_height_m) == (None, None)
    assert ref.transfer_height_for(1.6) == ref.transfer_height_for(None) == pytest.approx(0.8 + 0.4 * DIRECTION[2], abs=1e-9)
    with_statures = HumanReference.from_demonstrations([_demo("d#1")])
    assert math.isnan(with_statures.transfer_height_for(None))  # the law needs the receiver's stature


def test_reference_refuses_what_it_cannot_measure() -> None:
    with pytest.raises(ValueError, match="at least one"):
        HumanReference.from_demonstrations([])
    demo = _demo("d#1")
    unlabelled = Demonstration("d#2", "P01", "P02", "pot", demo.time_s, demo.giver_left, demo.giver_right,
                               demo.receiver_left, demo.receiver_right, demo.object, np.zeros(len(demo), int), RATE_HZ)
    with pytest.raises(ValueError, match="d#2"):
        HumanReference.from_demonstrations([demo, unlabelled])


def test_reference_round_trips_through_json() -> None:
    ref = HumanReference.from_demonstrations([_demo("d#1"), _demo("d#2", receiver_z_m=0.9, pair=("P03", "P04"))])
    assert HumanReference.from_dict(json.loads(json.dumps(ref.to_dict()))) == ref
    with pytest.raises(ValueError, match=r"missing keys \['giver_share'\]"):
        HumanReference.from_dict({k: v for k, v in ref.to_dict().items() if k != "giver_share"})


def test_likeness_compares_robot_with_the_reference() -> None:
    ref = HumanReference.from_demonstrations([_demo("d#1", receiver_z_m=0.7), _demo("d#2", receiver_z_m=0.9)])
    # The robot reaches twice as far in 1.5 s, 5 cm above the human law for its receiver.
    giver_z = ref.transfer_height_for(1.6) + 0.05 - 0.8 * DIRECTION[2]
    robot = [_robot_track(_jittered(3.5, seed=s), reach_m=0.8, reach_s=1.5, receiver_z_m=0.8, giver_z_m=giver_z)
             for s in range(3)]
    out = human_likeness(robot, ref)
    assert out["peak_speed_ratio"] == pytest.approx((0.8 / 1.5) / (0.4 / 1.0), rel=0.03)
    assert out["reach_duration_ratio"] == pytest.approx((START_S + 1.5) / (START_S + 1.0), rel=0.02)
    assert out["giver_share"] == pytest.approx(0.8 / 1.1, abs=1e-3)
    assert out["giver_share_human"] == pytest.approx(0.4 / 0.7, abs=1e-9)
    assert out["transfer_height_error_m"] == pytest.approx(0.05, abs=1e-3)
    assert out["transfer_height_abs_error_m"] == pytest.approx(0.05, abs=1e-3)
    assert (out["n_handovers"], out["skipped"], len(out["per_handover"])) == (3, 0, 3)
    json.dumps(out, allow_nan=False)


def test_a_failed_handover_is_skipped_and_counted() -> None:
    ref = HumanReference.from_demonstrations([_demo("d#1")])
    good = [_robot_track(_uniform(3.0), reach_m=0.5), _robot_track(_uniform(3.0), reach_m=0.6)]
    failed = _robot_track(_uniform(3.0), transfers=False)
    assert failed.transfer_index is None
    out = human_likeness([good[0], failed, good[1]], ref)
    alone = human_likeness(good, ref)
    assert (out["n_handovers"], out["skipped"]) == (2, 1)
    assert out["per_handover"][1] == {"index": 1, "transferred": False}
    for key in ("peak_speed_ratio", "reach_duration_ratio", "giver_share", "transfer_height_error_m"):
        assert out[key] == alone[key]
    nothing = human_likeness([failed], ref)
    assert (nothing["n_handovers"], nothing["skipped"], nothing["peak_speed_ratio"], nothing["giver_share"]) == (0, 1, None, None)
    json.dumps(nothing, allow_nan=False)


def _holding_like_the_take(track: HandoverTrack) -> HandoverTrack:
    """The same track with the giver's hands moved by HOLDING_OFFSET: robot TCPs that hold
    the object where a take's giver held it."""
    return HandoverTrack(track.time_s, track.giver_left + HOLDING_OFFSET, track.giver_right + HOLDING_OFFSET,
                         track.receiver_left, track.receiver_right, transfer_index=track.transfer_index,
                         release_index=track.release_index)


def test_replay_compares_where_the_object_is_held() -> None:
    """A robot whose TCPs hold the object where the take's giver held it (hand markers plus
    the take's holding offset) follows that giver exactly; one at the bare hand markers is
    off by the offset."""
    demo = _demo("d#1")
    time_s = _jittered(float(demo.time_s[-1]) + 0.5, seed=4)
    markers = _robot_track(time_s)
    holding = _holding_like_the_take(markers)
    np.testing.assert_allclose(holding_offset(demo), HOLDING_OFFSET, atol=1e-12)
    assert path_metrics(holding, demo)["path_rmse_m"] == pytest.approx(0.0, abs=2e-3)
    assert path_metrics(markers, demo)["path_rmse_m"] == pytest.approx(0.07, abs=2e-3)


def test_replay_path_of_an_offset_robot_is_the_offset() -> None:
    demo = _demo("d#1")
    # Same motion, 5 cm to the side (orthogonal to every movement), on jittered stamps.
    time_s = _jittered(float(demo.time_s[-1]) + 0.5, seed=5)
    robot = _robot_track(time_s)
    side = np.array([0.0, 0.05, 0.0]) + HOLDING_OFFSET
    shifted = HandoverTrack(time_s, robot.giver_left + side, robot.giver_right + side, robot.receiver_left,
                            robot.receiver_right, transfer_index=robot.transfer_index, release_index=robot.release_index)
    out = path_metrics(shifted, demo)
    assert out["path_rmse_m"] == pytest.approx(0.05, abs=1e-3)
    assert out["path_dtw_m"] == pytest.approx(0.05, abs=1e-3)
    assert out["compared_s"] == pytest.approx(demo.time_s[-1])
    assert out["arrival_time_error_s"] == pytest.approx(0.0, abs=1.5 / RATE_HZ)


def test_replay_of_a_slower_shorter_robot() -> None:
    demo = _demo("d#1")
    robot = _holding_like_the_take(_robot_track(_uniform(1.7), reach_s=1.3))  # ends mid-hold, 0.3 s late
    out = path_metrics(robot, demo)
    assert out["compared_s"] == pytest.approx(robot.time_s[-1], abs=1e-9)
    assert out["arrival_time_error_s"] == pytest.approx(0.3, abs=1.5 / RATE_HZ)
    assert out["path_rmse_m"] > out["path_dtw_m"] > 0.0  # lagging behind: time warping forgives the delay
    failed = path_metrics(_holding_like_the_take(_robot_track(_uniform(1.5), transfers=False)), demo)
    assert failed["arrival_time_error_s"] is None and failed["path_rmse_m"] < 1e-9
