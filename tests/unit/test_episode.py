"""How a handover ends is judged on real simulator states; stale messages are told apart."""

import pytest

from shared.contract import Event, ReceiverHands, RobotCommand
from shared.episode import EpisodeGate
from shared.sim.episode import EpisodeConfig, EpisodeMonitor, Outcome
from shared.errors import ConfigError
from shared.sim import Simulator


@pytest.fixture(scope="module")
def sim() -> Simulator:
    return Simulator()


def _run(sim: Simulator, monitor: EpisodeMonitor, seconds: float, gripper_m: float):
    start = sim.state()
    for _ in range(int(seconds / 0.02)):
        sim.apply_command(start.q, [gripper_m, gripper_m])
        report = monitor.update(sim.step(0.02))
        if report is not None:
            return report
    return None


def test_opening_with_nobody_there_is_a_drop(sim):
    start = sim.reset("dishes")
    monitor = EpisodeMonitor(EpisodeConfig(), index=3, object_name="dishes", start=start)
    report = _run(sim, monitor, 3.0, gripper_m=0.08)
    assert report is not None and report.outcome is Outcome.DROPPED
    assert report.detail()["dropped"] is True and report.detail()["index"] == 3
    assert report.released_at_s is not None and report.released_at_s < 0.2


def test_holding_still_times_out_with_the_grip_width_kept(sim):
    start = sim.reset("book")
    monitor = EpisodeMonitor(EpisodeConfig(timeout_s=1.0), index=0, object_name="book", start=start)
    report = _run(sim, monitor, 3.0, gripper_m=0.0)
    assert report is not None and report.outcome is Outcome.TIMED_OUT
    assert 1.0 < report.duration_s < 1.1
    assert report.robot_hold_width_error_max_m < 1e-3
    assert report.hand_speed_max_mps < 0.01  # held still: no speed invented from noise
    assert report.released_at_s is None


def test_the_gate_admits_only_what_descends_from_after_the_start():
    gate = EpisodeGate()
    gate.start(Event(kind="handover_start", stamp=100.0, origin=100.0))
    assert gate.admits(ReceiverHands(left=[1, 0, 1], right=[1, 0.3, 1], stamp=100.2, origin=100.2))
    late_but_old = RobotCommand(q=[0.0] * 14, gripper=[0, 0], stamp=100.5, origin=99.9)
    assert not gate.admits(late_but_old)


def test_an_episode_needs_objects_and_a_positive_timeout():
    with pytest.raises(ConfigError):
        EpisodeConfig(objects=())
    with pytest.raises(ConfigError):
        EpisodeConfig(timeout_s=0.0)


def test_screen_drops_and_counts_what_precedes_the_start():
    from shared.bus import Counters

    counters = Counters()
    start = Event(kind="handover_start", stamp=100.0, origin=100.0)
    stale = ReceiverHands(left=[1, 0, 1], right=[1, 0.3, 1], stamp=100.1, origin=99.5)
    fresh = ReceiverHands(left=[1, 0, 1], right=[1, 0.3, 1], stamp=100.2, origin=100.2)
    gate = EpisodeGate()
    assert list(gate.screen([start, stale], counters)) == [start]
    assert list(gate.screen([stale, fresh], counters)) == [fresh]  # the start is remembered
    assert counters.snapshot()["from_previous_handover"] == 2



def test_a_receiver_palm_pressing_the_held_object_is_measured_apart(sim):
    """A palm pushed 8 mm into the near face of a held book: the sim says the receiver
    touches it, and whatever that push does to the grip width goes to the contact figure,
    not to the robot-alone one (which the robot's own commands decide)."""
    import numpy as np

    from shared.mocap.receiver_params import GraspPoints
    from shared.objects import get_object

    book = get_object("book")
    start = sim.reset("book")
    monitor = EpisodeMonitor(EpisodeConfig(timeout_s=2.0), index=0, object_name="book", start=start)
    assert not start.receiver_touches
    left, right = (start.object_pos_m + offset + [-0.015, 0.0, 0.0]
                   for offset in GraspPoints().offsets_m(book.size_m[1] / 2, book.size_m[0] / 2))
    touched, report = [], None
    for _ in range(150):
        sim.set_receiver_hands(left, right, grasping=False)  # pressing, not taking it
        sim.apply_command(start.q, [0.0, 0.0])
        state = sim.step(0.02)
        touched.append(state.receiver_touches)
        report = report or monitor.update(state)
    assert report is not None and any(touched)
    assert report.receiver_contact_width_error_max_m > 0.0
    assert report.detail()["receiver_contact_width_error_max_m"] == report.receiver_contact_width_error_max_m
    assert np.isfinite(report.robot_hold_width_error_max_m)
