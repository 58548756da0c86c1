"""The synthetic reactive receiver: reach, grasp, retreat, repeat; reach limits; determinism."""

from __future__ import annotations

import numpy as np
import pytest

from shared.errors import ConfigError, ContractError
from shared.mocap.min_jerk import MinJerkTracker
from shared.mocap.receiver import ReactiveReceiver
from shared.mocap.receiver_params import GraspPoints, ReceiverParams, ReceiverRanges, varied_receiver_params
from shared.mocap.source import MocapFrame, ObjectObservation, Phase

DT_S = 0.01


def run(
    receiver: ReactiveReceiver, duration_s: float, object_m=(0.5, 0.0, 1.1), release_after_s: float | None = 0.3
) -> list[MocapFrame]:
    """Drive the receiver like the simulator: the robot releases ``release_after_s`` into a transfer."""
    frames = []
    transfer_since: float | None = None
    for i in range(int(duration_s / DT_S)):
        now_s = i * DT_S
        position = object_m(now_s) if callable(object_m) else object_m
        if receiver.phase is Phase.TRANSFER:
            transfer_since = now_s if transfer_since is None else transfer_since
        elif receiver.phase is Phase.IDLE:
            transfer_since = None
        held_s = None if transfer_since is None else now_s - transfer_since
        released = release_after_s is not None and held_s is not None and held_s >= release_after_s
        scene = ObjectObservation(position=np.asarray(position), half_width_m=0.15, released=released)
        frames.append(receiver.next_frame(now_s, scene=scene))
    return frames


def test_min_jerk_matches_closed_form_and_is_bell_shaped() -> None:
    tracker = MinJerkTracker(np.zeros(3))
    goal, duration_s = np.array([0.4, 0.0, 0.2]), 1.0
    positions = [tracker.step(goal, duration_s - i * DT_S, DT_S) for i in range(130)]
    tau = np.arange(1, 89) * DT_S  # re-planning is exact until the 0.12 s horizon floor
    expected = goal * (10 * tau**3 - 15 * tau**4 + 6 * tau**5)[:, None]
    np.testing.assert_allclose(positions[:88], expected, atol=1e-9)
    np.testing.assert_allclose(positions[-1], goal, atol=1e-4)
    speed = np.linalg.norm(np.diff(np.array(positions), axis=0), axis=1) / DT_S
    assert 0.45 <= (np.argmax(speed) + 1) * DT_S <= 0.55
    assert speed.max() == pytest.approx(1.875 * np.linalg.norm(goal), rel=0.01)


@pytest.mark.parametrize("height_m", [1.55, 1.95])
@pytest.mark.parametrize("object_m", [(0.4, 0.0, 1.0), (0.6, 0.05, 1.2), (0.5, -0.05, 1.1)])
def test_short_and_tall_receivers_take_the_object(height_m: float, object_m: tuple[float, float, float]) -> None:
    receiver = ReactiveReceiver(ReceiverParams(height_m=height_m, max_handovers=1))
    frames = run(receiver, 5.0, object_m)
    phases = [f.phase for f in frames]
    assert Phase.TRANSFER in phases and receiver.handover_count == 1
    grasp = [f for f in frames if f.phase is Phase.TRANSFER][5]
    assert grasp.left[1] < object_m[1] < grasp.right[1]  # facing -x: its left hand is on -y
    assert np.linalg.norm(grasp.left - (np.array(object_m) + [0.06, -0.09, 0.0])) < 0.02
    order = [p for i, p in enumerate(phases) if i == 0 or p is not phases[i - 1]]
    assert order == [Phase.IDLE, Phase.REACH, Phase.TRANSFER, Phase.RETREAT, Phase.IDLE]


def test_retreat_carries_toward_the_body_then_repeats() -> None:
    receiver = ReactiveReceiver(ReceiverParams(pause_between_s=0.5, hesitation_s=0.2))
    frames = run(receiver, 12.0)
    assert receiver.handover_count >= 3
    retreat_end = [
        f for f, after in zip(frames, frames[1:]) if f.phase is Phase.RETREAT and after.phase is Phase.IDLE
    ]
    assert retreat_end and retreat_end[0].left[0] > 0.6  # pulled back toward the receiver (+x)


def test_without_a_scene_it_reaches_the_default_object_and_times_out_the_hold() -> None:
    receiver = ReactiveReceiver(ReceiverParams(hold_timeout_s=0.5, max_handovers=2))
    phases = [receiver.next_frame(i * DT_S).phase for i in range(800)]
    assert receiver.handover_count == 2 and phases[-1] is Phase.IDLE
    assert phases.count(Phase.TRANSFER) == pytest.approx(100, abs=4)


def test_out_of_reach_object_is_reported_and_abandoned() -> None:
    receiver = ReactiveReceiver(ReceiverParams(height_m=1.55, reach_timeout_s=2.0, max_handovers=1))
    frames = run(receiver, 4.0, (0.0, 0.0, 2.0))
    assert not receiver.status.reachable
    assert receiver.handover_count == 0 and receiver.status.abandoned_count == 1
    shoulder_to_hand = np.linalg.norm(frames[150].left - receiver.body.shoulders(receiver.status.lean_rad)[0, 0])
    assert shoulder_to_hand <= receiver.body.reach_m + 1e-6


def test_follows_a_moving_object_without_jumps() -> None:
    def moving(now_s: float) -> tuple[float, float, float]:
        return (0.5 + 0.05 * np.sin(2.0 * now_s), 0.05 * np.sin(1.3 * now_s), 1.1)

    receiver = ReactiveReceiver(ReceiverParams(max_handovers=1))
    frames = run(receiver, 4.0, moving, release_after_s=1.0)
    steps = np.linalg.norm(np.diff([f.left for f in frames], axis=0), axis=1)
    assert steps.max() < 2.0 * DT_S  # under 2 m/s everywhere
    held = [(f, i) for i, f in enumerate(frames) if f.phase is Phase.TRANSFER]
    assert held, "never grasped the moving object"
    frame, i = held[-1]
    target = np.array(moving(i * DT_S)) + [0.06, -0.09, 0.0]
    assert np.linalg.norm(frame.left - target) < 0.02


def test_mid_reach_pause_stops_the_hands() -> None:
    receiver = ReactiveReceiver(ReceiverParams(mid_reach_pause_s=0.4, max_handovers=1))
    frames = run(receiver, 4.0)
    reach = np.array([f.left for f in frames if f.phase is Phase.REACH])
    speed = np.linalg.norm(np.diff(reach, axis=0), axis=1) / DT_S
    middle = speed[len(speed) // 4 : 3 * len(speed) // 4]
    assert middle.min() < 0.01 < speed.max()


def test_same_seed_same_motion_and_varied_receivers() -> None:
    params = varied_receiver_params(seed=7, count=4)
    assert params == varied_receiver_params(seed=7, count=4)
    assert params != varied_receiver_params(seed=8, count=4)
    ranges = ReceiverRanges()
    assert all(ranges.height_m[0] <= p.height_m <= ranges.height_m[1] for p in params)
    a = run(ReactiveReceiver(params[0]), 3.0)
    b = run(ReactiveReceiver(params[0]), 3.0)
    np.testing.assert_array_equal([f.right for f in a], [f.right for f in b])
    fixed = varied_receiver_params(seed=7, count=2, pause_between_s=0.25)
    assert all(p.pause_between_s == 0.25 for p in fixed)


def test_invalid_parameters_and_time_raise() -> None:
    with pytest.raises(ConfigError, match="height_m"):
        ReceiverParams(height_m=2.5)
    with pytest.raises(ConfigError, match="arm_span_m"):
        ReceiverParams(height_m=1.7, arm_span_m=1.2)
    assert ReceiverParams(height_m=1.8).arm_span_m == 1.8
    receiver = ReactiveReceiver()
    receiver.next_frame(1.0)
    with pytest.raises(ContractError, match="backwards"):
        receiver.next_frame(0.5)


def test_keeps_its_grip_on_an_attached_object_and_retreats_with_it() -> None:
    """In the simulator the palms attach to the object's near face, short of the nominal
    grasp points, and the object then moves with the hands. A receiver that kept aiming at
    object + nominal offset would drag the object toward the robot; it must hold still on
    the object until the robot releases, then carry it toward its own body (+x)."""
    receiver = ReactiveReceiver(ReceiverParams(hesitation_s=0.0, variability=0.0, max_handovers=1))
    start = np.array([0.5, 0.0, 1.1])
    attach_gap_m = 0.07  # palms touch the near face this far from the nominal grasp points
    weld: np.ndarray | None = None  # object - hands centre, frozen at contact
    objects, phases = [], []
    for i in range(int(4.0 / DT_S)):
        now_s = i * DT_S
        hands = 0.5 * (receiver._hands[0].position + receiver._hands[1].position)
        nominal = start + [0.06, 0.0, 0.0]
        if weld is None and np.linalg.norm(hands - nominal) <= attach_gap_m:
            weld = start - hands
        position = start if weld is None else hands + weld
        released = weld is not None and now_s >= 2.5
        frame = receiver.next_frame(now_s, scene=ObjectObservation(position=position, half_width_m=0.15,
                                                                      released=released))
        objects.append(position)
        phases.append(frame.phase)
    assert weld is not None and receiver.handover_count == 1
    held = np.array([o for o, p, i in zip(objects, phases, range(len(objects)))
                     if p is Phase.TRANSFER and i * DT_S < 2.5])
    assert len(held) > 50
    assert held[:, 0].min() > start[0] - 0.03  # the hands stop on it, not dragged toward the robot
    assert np.ptp(held[len(held) // 2 :, 0]) < 0.001  # and then hold still
    assert objects[-1][0] > start[0] + 0.05  # carried toward the receiver's body


def test_grasp_points_touch_the_near_face_of_boxes_and_round_objects() -> None:
    grasp = GraspPoints()
    left, right = grasp.offsets_m(0.2, 0.15)
    assert left[0] == pytest.approx(0.15 + grasp.near_face_offset_m)
    assert (left[1], right[1]) == pytest.approx((-0.12, 0.12))  # facing the robot, left is -y
    round_left, _ = grasp.offsets_m(0.13, 0.12, rounded=True)
    inner_m = 0.6 * 0.13 - grasp.palm_half_thickness_m
    face_m = round_left[0] - grasp.near_face_offset_m
    assert face_m**2 + inner_m**2 == pytest.approx(0.12**2)  # the palm's inner edge on the sphere
    assert face_m < 0.12


def _attach_when_near(attached_rule, duration_s: float = 2.0):
    """Receiver reaching for a still box 0.3 m deep; ``attached_rule(gap_m)`` decides contact."""
    receiver = ReactiveReceiver(ReceiverParams(hesitation_s=0.0, variability=0.0, max_handovers=1))
    position = np.array([0.5, 0.0, 1.1])
    target = position + GraspPoints().offsets_m(0.15, 0.15)[0]
    phases, gaps = [], []
    for i in range(int(duration_s / DT_S)):
        gap_m = float(np.linalg.norm(receiver._hands[0].position - target))
        scene = ObjectObservation(position=position, half_width_m=0.15, half_depth_m=0.15,
                                  attached=attached_rule(gap_m))
        phases.append(receiver.next_frame(i * DT_S, scene=scene).phase)
        gaps.append(gap_m)
    return phases, gaps


def test_an_attached_observation_starts_the_hold_before_the_hands_arrive() -> None:
    phases, gaps = _attach_when_near(lambda gap_m: gap_m < 0.04)
    first = phases.index(Phase.TRANSFER)
    assert 0.02 < gaps[first] < 0.04  # beyond the 2 cm arrival tolerance: the contact said so


def test_without_contact_reported_the_receiver_waits_for_arrival() -> None:
    phases, gaps = _attach_when_near(lambda gap_m: False)
    first = phases.index(Phase.TRANSFER)
    assert gaps[first] <= ReceiverParams().arrival_tolerance_m + 1e-9


def test_varied_receivers_reach_like_the_datasets_receivers() -> None:
    """Issue 9 item 7: the synthetic receivers start and peak like the people of data/demos,
    by the estimator the human-likeness measures use (a hand moves above 5 cm/s)."""
    from pathlib import Path

    from shared.data import load_dataset
    from shared.learning.likeness import HandoverTrack, hand_speeds, receiver_peak_speed_mps

    def onset_s(track: HandoverTrack) -> float:
        speeds = hand_speeds(track, receiver=True)
        return float(speeds.time_s[np.argmax(np.maximum(speeds.left_mps, speeds.right_mps) > 0.05)] - track.time_s[0])

    demos, _ = load_dataset(Path(__file__).resolve().parents[2] / "data" / "demos")
    people = [HandoverTrack.from_demonstration(d) for d in demos]
    synthetic = []
    for params in varied_receiver_params(seed=3, count=24):
        frames = run(ReactiveReceiver(params), 3.0, object_m=(0.45, 0.0, 1.0), release_after_s=None)
        took = next(i for i, f in enumerate(frames) if f.phase is Phase.TRANSFER)
        hands = np.array([[f.left, f.right] for f in frames])
        still = np.tile([0.3, 0.0, 1.0], (len(frames), 1))
        synthetic.append(HandoverTrack(np.arange(len(frames)) * DT_S, still, still, hands[:, 0], hands[:, 1],
                                       transfer_index=took, release_index=took))
    for measure, tolerance in ((receiver_peak_speed_mps, 0.2), (onset_s, 0.1)):
        human = np.median([measure(t) for t in people])
        robot_side = np.median([measure(t) for t in synthetic])
        assert abs(robot_side - human) <= tolerance * (human if measure is receiver_peak_speed_mps else 1.0), (
            measure.__name__, robot_side, human)


def test_varied_receivers_rest_their_hands_where_the_datasets_receivers_do() -> None:
    """Issue 9: the distance a handover closes starts where the people of data/demos rest
    their hands (x, in front of the giver's frame). Nearer, the loop's reach took 0.8 of the
    data's time with everything else alike."""
    from pathlib import Path

    from shared.data import load_dataset
    from shared.mocap.receiver_body import ReceiverBody

    demos, _ = load_dataset(Path(__file__).resolve().parents[2] / "data" / "demos")
    people = np.array([0.5 * (d.receiver_left[0, 0] + d.receiver_right[0, 0]) for d in demos])
    bodies = [ReceiverBody(p) for p in varied_receiver_params(seed=3, count=200)]
    synthetic = np.array([0.5 * (b.rest_left[0] + b.rest_right[0]) for b in bodies])
    np.testing.assert_allclose(np.percentile(synthetic, [10, 50, 90]), np.percentile(people, [10, 50, 90]), atol=0.03)
    default = ReceiverBody(ReceiverParams())
    assert abs(0.5 * (default.rest_left[0] + default.rest_right[0]) - np.median(people)) <= 0.01
