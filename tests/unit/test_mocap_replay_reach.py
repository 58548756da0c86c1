"""A recorded receiver reaches for the robot's object, then the synthetic receiver takes hold."""

from pathlib import Path

import numpy as np

from shared.data import load_dataset
from shared.mocap import ObjectObservation, Phase
from shared.mocap.replay import DemonstrationReplay
from shared.mocap.replay_reach import ReplayThenReceiver, receiver_like

DEMOS = Path(__file__).resolve().parents[2] / "data" / "demos"
RATE_HZ = 120.0


def _take():
    demos, _ = load_dataset(DEMOS, pairs=("P09_P10",))
    return demos[0]


def _run(source: ReplayThenReceiver, scene: ObjectObservation, duration_s: float) -> tuple[np.ndarray, list[bool]]:
    hands, replaying = [], []
    for k in range(int(duration_s * RATE_HZ)):
        frame = source.next_frame(10.0 + k / RATE_HZ, scene=scene)
        hands.append(np.concatenate([frame.left, frame.right]))
        replaying.append(source.replaying)
    return np.array(hands), replaying


def _started(source: ReplayThenReceiver) -> ReplayThenReceiver:
    source.on_handover_start(None)  # type: ignore[arg-type]  (the source ignores the event's content)
    return source


def test_the_recorded_reach_plays_until_contact_then_continues_without_a_jump() -> None:
    take = _take()
    i = int(np.flatnonzero(take.phase == 1)[0])
    # the robot holds the object where the human giver held it when the receiver took hold
    scene = ObjectObservation(position=take.object[i], half_width_m=0.15, half_depth_m=0.05)
    source = _started(ReplayThenReceiver(take, receiver_like(take)))
    hands, replaying = _run(source, scene, 3.0)
    switch = replaying.index(False)
    replay = DemonstrationReplay(take)
    for k in range(switch):
        expected = replay.next_frame(10.0 + k / RATE_HZ)
        np.testing.assert_allclose(hands[k], np.concatenate([expected.left, expected.right]))
    assert source.handoffs == 1 and 0.3 < switch / RATE_HZ < 2.5
    steps = np.linalg.norm(np.diff(hands.reshape(len(hands), 2, 3), axis=0), axis=2)
    recorded = steps[: switch - 1].max()
    assert steps[switch - 2 : switch + 3].max() <= 1.5 * recorded + 1e-3  # no jump at the switch
    assert source.next_frame(10.0 + 3.0, scene=scene).phase in (Phase.TRANSFER, Phase.RETREAT)


def test_an_object_out_of_the_recorded_path_is_reached_by_the_synthetic_receiver() -> None:
    take = _take()
    scene = ObjectObservation(position=np.array([0.45, 0.0, 1.0]), half_width_m=0.15, half_depth_m=0.05)
    source = _started(ReplayThenReceiver(take, receiver_like(take)))
    _run(source, scene, 4.0)
    assert source.handoffs == 1  # at the take's transfer label at the latest
    frame = source.next_frame(10.0 + 4.0, scene=scene)
    offsets = receiver_like(take).grasp.offsets_m(0.15, 0.05)
    assert np.linalg.norm(frame.left - (scene.position + offsets[0])) < 0.03


def test_every_handover_replays_the_take_from_its_start() -> None:
    take = _take()
    scene = ObjectObservation(position=np.array([0.45, 0.0, 1.0]), half_width_m=0.15, half_depth_m=0.05)
    source = _started(ReplayThenReceiver(take, receiver_like(take)))
    first = source.next_frame(10.0, scene=scene)
    _run(source, scene, 2.0)
    source.on_handover_start(None)  # type: ignore[arg-type]
    again = source.next_frame(20.0, scene=scene)
    np.testing.assert_allclose(again.left, first.left)
    assert source.replaying and again.height_m == receiver_like(take).height_m


def test_between_handovers_the_person_waits_where_the_take_starts() -> None:
    """Before the first handover and once the synthetic receiver is back at rest, the hands
    hold the take's first frame, so a handover's start never shows a jump."""
    take = _take()
    scene = ObjectObservation(position=np.array([0.45, 0.0, 1.0]), half_width_m=0.15, half_depth_m=0.05)
    source = ReplayThenReceiver(take, receiver_like(take))
    first = DemonstrationReplay(take).next_frame(0.0)
    start = np.concatenate([first.left, first.right])
    waiting, _ = _run(source, scene, 3.0)  # no handover has started: 3 s of the same pose
    np.testing.assert_allclose(waiting, np.tile(start, (len(waiting), 1)))
    assert source.next_frame(13.0, scene=scene).phase is Phase.IDLE
    source.on_handover_start(None)  # type: ignore[arg-type]
    released = ObjectObservation(position=scene.position, half_width_m=0.15, half_depth_m=0.05, released=True)
    t_s, frames = 20.0, []
    for k in range(int(12.0 * RATE_HZ)):  # reach, hold, retreat (the robot lets go), rest
        frame = source.next_frame(t_s + k / RATE_HZ, scene=scene if k < 4 * RATE_HZ else released)
        frames.append(np.concatenate([frame.left, frame.right]))
    assert source.handoffs == 1
    np.testing.assert_allclose(frames[-1], start)  # back to waiting at the take's start
    assert source.next_frame(t_s + 12.5, scene=released).phase is Phase.IDLE


def test_recorded_hands_never_reach_into_the_robots_object() -> None:
    """The take's receiver held its object by the sides, ahead of the centre; the robot's
    object is deep enough that those hands would be inside it. The synthetic receiver takes
    over before a palm reaches the near face, and its palms stop at that face."""
    from shared.receiver_palm import PALM_HALF_LENGTH_M

    take = _take()
    i = int(np.flatnonzero(take.phase == 1)[0])
    recorded = 0.5 * (take.receiver_left[i] + take.receiver_right[i])
    centre = recorded - np.array([0.12, 0.0, 0.0])  # the recorded hands 12 cm ahead of it
    scene = ObjectObservation(position=centre, half_width_m=0.21, half_depth_m=0.15)
    face_m = centre[0] + 0.15 + PALM_HALF_LENGTH_M  # a palm centre nearer than this is in the object
    source = _started(ReplayThenReceiver(take, receiver_like(take)))
    hands, replaying = _run(source, scene, 3.0)
    assert source.handoffs == 1
    assert hands[:, [0, 3]].min() >= face_m - 0.005, hands[:, [0, 3]].min() - face_m
    switch = replaying.index(False)
    assert hands[switch - 1, [0, 3]].min() - face_m <= 0.1 + 0.02  # handed off on the way, close to it
