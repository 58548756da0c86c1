"""The franka driver against franky-sim (the libfranka protocol, MuJoCo physics) on loopback.

Each test starts what it needs: franky-sim on its own loopback addresses (one arm
per address: libfranka's ports are fixed), a router, ``handover run franka``. The
simulated arms are FR3s, so the cell runs with ``robot.model=fr3``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import numpy as np
import pytest

from services.cli.demo.cell import wait_for_services
from shared.robot.franka_limits import FR3, PANDA
from tests.integration.franky_sim import FrankySim, Probe

pytestmark = [pytest.mark.integration, pytest.mark.slow]

FR3_ARGS = ("--set", "robot.model=fr3")
NO_TIMEOUT = ("--set", "episode.timeout_s=600")  # the tests drive the arms themselves
# A loaded test machine stalls the bus for a few hundred ms at times; the default
# 0.2 s watchdog would then (rightly) stop the arms mid-wave. The tests' bound:
WATCHDOG = ("--set", "franka.limiter.watchdog_s=0.5")
# The streamed velocity never exceeds the model's limit as the driver narrowed it (franky
# reports the Panda's for any arm); the reference stays below velocity_scale of it, and
# the position correction may add up to the rest while franky-sim's arm trails it.
STREAM_BOUND = np.minimum(FR3.array("velocity_rad_s"), PANDA.array("velocity_rad_s"))


@pytest.fixture(scope="module")
def arms() -> Iterator[FrankySim]:
    sim = FrankySim(("127.0.0.12", "127.0.0.13"))
    sim.start()
    try:
        yield sim
    finally:
        sim.stop()


@contextmanager
def _judged_only_in_real_time(sim: FrankySim, what: str, since_s: float | None = None) -> Iterator[None]:
    """Assertions on timing-bound behaviour (tracking, handovers finishing): when one fails
    while franky-sim fell behind the wall clock, skip with the factor it measured instead.
    The driver streams against the wall clock and the arm integrates on franky-sim's, so
    on a machine too slow for franky-sim's Python 1 kHz loop (seen: 0.21x) neither can be
    judged; when franky-sim kept up, the failure stands. ``since_s``: when what is judged
    began (monotonic; default: now)."""
    start_s = time.monotonic() if since_s is None else since_s
    try:
        yield
    except AssertionError as failure:
        slowest = sim.slowest_factor(start_s, time.monotonic())
        if slowest is None:
            raise
        pytest.skip(f"franky-sim ran at {slowest:.2f}x real time during {what}, so it cannot be judged "
                    f"on this machine now ({str(failure)[:2000]})")


def _driver(cell, sim: FrankySim, *args: str):
    return cell.service("franka", "--left", sim.hosts[0], "--right", sim.hosts[1], *FR3_ARGS, *args)


def _armed(probe: Probe, timeout_s: float = 90.0) -> np.ndarray:
    """Wait for the driver's first handover_start; the measured q then (the holding posture)."""
    probe.wait_for(lambda trace: trace.events_of("handover_start"), timeout_s, "handover_start")
    return np.array(probe.latest_state().q)


def _speeds(probe: Probe, start_s: float, end_s: float, window_s: float = 0.1) -> np.ndarray:
    """Per-joint speed [rad/s] of the measured states received in [start_s, end_s), each
    over at least ``window_s`` of the states' own stamps: a state is published up to a
    stream cycle after its measurement, so single intervals jitter."""
    stamps, q = probe.trace.q_between(start_s, end_s, stamps=True)
    later = np.searchsorted(stamps, stamps + window_s)
    keep = later < len(stamps)
    first, last = np.nonzero(keep)[0], later[keep]
    return np.abs(q[last] - q[first]) / (stamps[last] - stamps[first])[:, None]


def _within_bound(speeds: np.ndarray) -> bool:
    """No joint faster than the streamed velocity's bound (30 % for timing jitter): a jump
    would be many times faster."""
    return bool(np.all(speeds <= 1.3 * np.tile(STREAM_BOUND, 2)))


def _still(probe: Probe, timeout_s: float, window_s: float = 0.5) -> np.ndarray:
    """Wait until the measured arms have not moved (2 mrad) for ``window_s``; their q then."""
    def quiet(trace) -> bool:
        now = time.monotonic()
        _, q = trace.q_between(now - window_s, now)
        return len(q) > 5 and float(np.max(np.ptp(q, axis=0))) < 2e-3

    probe.wait_for(quiet, timeout_s, "the arms holding still")
    return np.array(probe.latest_state().q)


MOVING = [0, 3, 7, 10]  # both shoulders and elbows


def _wave(probe: Probe, hold: np.ndarray) -> tuple[float, Callable[[float], np.ndarray]]:
    """Stream a 0.15 rad, 0.5 Hz wave of the MOVING joints about ``hold`` from now on;
    its start (wall clock: the wave and the states' stamps share it) and shape."""
    amplitude = np.zeros(14)
    amplitude[MOVING] = 0.15
    start = time.time()
    wave = lambda t: hold + amplitude * np.sin(np.pi * (t - start))  # noqa: E731
    probe.stream(lambda t: (wave(t), [0.0, 0.0]))
    return start, wave


def test_driver_tracks_a_moving_stream(cell, arms):
    _driver(cell, arms, *NO_TIMEOUT, *WATCHDOG)
    with Probe(cell.endpoint, cell.cell) as probe:
        _armed(probe)
        hold = _still(probe, 20.0)
        start, wave = _wave(probe, hold)
        waved_s = time.monotonic()
        time.sleep(4.5)
        times, q = probe.trace.q_stamped(start + 1.0, start + 4.0)
        assert np.all(np.ptp(q[:, MOVING], axis=0) > 0.8 * 2 * 0.15)
        still = [j for j in range(14) if j not in MOVING]
        assert np.max(np.abs(q[:, still] - hold[still])) < 0.02  # the other joints hold
        assert _within_bound(_speeds(probe, waved_s, time.monotonic()))
        lags = np.arange(0.0, 0.5, 0.005)  # up to a quarter of the wave's period
        signal = np.sqrt(np.mean((np.array([wave(t) for t in times]) - hold)[:, MOVING] ** 2))
        errors = [np.sqrt(np.mean((q - np.array([wave(t - lag) for t in times]))[:, MOVING] ** 2)) for lag in lags]
        best = int(np.argmin(errors))
        streams = [e.detail for e in probe.trace.events_of("franka_stream")]
        failure = (f"tracking RMS error {errors[best]:.4f} rad (wave RMS {signal:.3f}) at lag {lags[best]:.3f} s; "
                   f"{streams}; franky-sim said: {arms.said() or 'nothing'}")
        # The arms follow the wave's shape and size. How closely and how late depends on
        # franky-sim keeping real time, which bench/bench_franka.py measures instead of a
        # timed assert here.
        with _judged_only_in_real_time(arms, "the wave", since_s=waved_s):
            assert errors[best] < 0.35 * signal, failure


def test_driver_stops_when_the_stream_goes_silent_and_resumes_without_a_jump(cell, arms):
    _driver(cell, arms, *NO_TIMEOUT, *WATCHDOG)
    with Probe(cell.endpoint, cell.cell) as probe:
        _armed(probe)
        _wave(probe, _still(probe, 20.0))
        probe.wait_for(lambda tr: len([e for e in tr.events_of("franka_stream")
                                       if e.detail["state"] == "resumed"]) >= 2, 5.0, "both arms following")
        time.sleep(1.5)  # mid-wave: the arms are moving
        probe.stream(None)
        probe.wait_for(lambda tr: len([e for e in tr.events_of("franka_stream")
                                       if e.detail["state"] == "stopped"]) >= 2, 5.0, "both arms stopping")
        held = _still(probe, 10.0)  # franky-sim's arms trail the stopped reference by its slowness
        time.sleep(1.0)
        times, q = probe.trace.q_between(time.monotonic() - 1.0, time.monotonic())
        assert np.max(np.abs(q - held)) < 2e-3, "the arms do not hold where they stopped"

        resume = time.monotonic()
        target = held.copy()
        target[[0, 7]] += 0.3  # the stream returns somewhere else: 0.3 rad away
        probe.stream(lambda t: (target, [0.0, 0.0]))
        probe.wait_for(lambda tr: len([e for e in tr.events_of("franka_stream")
                                       if e.detail["state"] == "resumed"]) >= 4, 5.0, "both arms resuming")
        probe.wait_for(lambda tr: np.max(np.abs(np.array(tr.states[-1][1].q) - target)) < 0.01, 20.0,
                       "the arms reaching the returned stream's target")
        assert _within_bound(_speeds(probe, resume - 0.2, time.monotonic())), "the resume jumped"


def test_out_of_range_commands_are_clipped_and_counted_and_the_hands_open_and_close(cell, arms):
    _driver(cell, arms, *NO_TIMEOUT)
    with Probe(cell.endpoint, cell.cell) as probe:
        hold = _armed(probe)
        beyond = hold.copy()
        beyond[3] = 0.5  # left elbow: an FR3's joint 4 stays below -0.1518 rad
        beyond[7] = hold[7] + 2.0  # right shoulder: a 2 rad jump in one command
        probe.stream(lambda t: (beyond, [0.0, 0.0]))
        time.sleep(3.0)
        stats = cell.cli("echo", f"handover/{cell.cell}/stats/franka", "--count", "1", "--timeout", "5")
        counters = __import__("json").loads(stats.stdout.splitlines()[0])["payload"]["counters"]
        assert counters["left_clipped_position"] > 0
        assert counters["right_clipped_velocity"] > 0
        state = probe.latest_state()
        assert state.q[3] <= FR3.upper_rad[3] + 0.01
        assert _within_bound(_speeds(probe, time.monotonic() - 3.0, time.monotonic()))

        probe.stream(lambda t: (hold, [0.08, 0.08]))
        probe.wait_for(lambda tr: min(tr.states[-1][1].gripper) > 0.075
                       and not any(tr.states[-1][1].held_by_robot), 15.0, "the hands opening")
        probe.stream(lambda t: (hold, [0.0, 0.0]))
        probe.wait_for(lambda tr: max(tr.states[-1][1].gripper) < 0.005
                       and all(tr.states[-1][1].held_by_robot), 15.0, "the hands closing and holding")


def test_a_franky_sim_restart_mid_stream_reconnects_and_never_sends_the_old_target(cell, arms):
    # the module's franky-sim, restarted here: a second one beside it would halve the CPU
    # each gets (an idle arm's 1 kHz loop still needs most of a core)
    sim = arms
    try:
        _driver(cell, sim, *NO_TIMEOUT, "--set", "franka.reconnect_max_s=0.5")
        with Probe(cell.endpoint, cell.cell) as probe:
            hold = _armed(probe)
            away = hold.copy()
            away[[0, 7]] += 0.4
            probe.stream(lambda t: (away, [0.0, 0.0]))
            time.sleep(0.6)  # mid-stream: the arms are on their way to `away`
            sim.stop()
            probe.wait_for(lambda tr: [e for e in tr.events_of("franka_connection")
                                       if not e.detail["connected"]], 10.0, "the lost connection reported")
            probe.stream(None)  # the old target is the last thing the driver heard
            sim.start()
            probe.wait_for(lambda tr: len([e for e in tr.events_of("franka_connection")
                                           if e.detail["connected"] and e.stamp > 0]) >= 4, 30.0, "reconnecting")
            # franky-sim came back at its own start posture; without a fresh command the
            # driver holds it there rather than resuming toward `away`
            held = _still(probe, 10.0)
            time.sleep(1.0)
            times, q = probe.trace.q_between(time.monotonic() - 1.0, time.monotonic())
            assert np.max(np.abs(q - held)) < 2e-3 and np.max(np.abs(held - away)) > 0.3
            resume = time.monotonic()
            probe.stream(lambda t: (away, [0.0, 0.0]))
            probe.wait_for(lambda tr: np.max(np.abs(np.array(tr.states[-1][1].q) - away)) < 0.01, 20.0,
                           "the arms reaching the fresh target")
            assert _within_bound(_speeds(probe, resume, time.monotonic()))
    finally:
        if sim.process is None:  # stopped by a failure above: the next tests need it serving
            sim.start()


def test_the_ik_tcp_is_the_tcp_the_robot_measures():
    """Our model (robot.model=fr3, the cell's mount) against the FR3's own forward
    kinematics (franky-sim computes it from franka_description's FR3). The pair compared
    is (q_d, O_T_EE_d): franky-sim 1.0.4 reports O_T_EE from a pinocchio buffer that the
    desired pose overwrites in the same step, so its O_T_EE is the pose of q_d, not of q."""
    import franky

    from shared.kinematics import BimanualIK, IkConfig
    from shared.robot import MountConfig, arm_base_positions, base_rotation

    sim = FrankySim(("127.0.0.16",))
    sim.start()
    try:
        robot = franky.Robot(sim.hosts[0], realtime_config=franky.RealtimeConfig.Ignore)
        mount = MountConfig(model="fr3")
        ik = BimanualIK(IkConfig(mount=mount, self_collisions=False))
        rng = np.random.default_rng(0)
        for _ in range(3):
            target = rng.uniform(FR3.array("lower_rad") * 0.5 + FR3.array("upper_rad") * 0.5 - 0.4,
                                 FR3.array("lower_rad") * 0.5 + FR3.array("upper_rad") * 0.5 + 0.4)
            robot.move(franky.JointMotion(target.tolist()))
            state = robot.state
            q_arm = np.array(state.q_d)
            O_T_EE = np.array(state.O_T_EE_d.matrix)
            for side, offset in (("left", 0), ("right", 7)):
                q = np.zeros(14)
                q[offset:offset + 7] = q_arm
                q[7 - offset: 14 - offset] = q_arm  # the other arm: any valid q
                T_world_base = np.eye(4)
                T_world_base[:3, :3] = base_rotation(mount, side)
                T_world_base[:3, 3] = arm_base_positions(mount)[0 if side == "left" else 1]
                ours = ik.tcp_transforms(q)[0 if side == "left" else 1]
                np.testing.assert_allclose(ours, T_world_base @ O_T_EE, atol=1e-6)
    finally:
        sim.stop()


def test_closed_loop_mocap_hsmm_grip_ik_franka_hands_an_object_over(cell, arms):
    """The whole pipeline with the franka driver in place of sim. What it shows: the
    services run unchanged against measured arm states, the stream moves both arms
    through a handover's reach, the hands release on the receiver's (mocap) hold and
    both handovers (two objects, two synthetic receivers) are judged succeeded. What it
    cannot: there is no object, so no grip force, slip or drop; holds are inferred from
    the hands' reports and the mocap."""
    pipeline = ["mocap", "hsmm", "grip", "ik"]
    for name in pipeline:
        cell.service(name, *FR3_ARGS)
    with Probe(cell.endpoint, cell.cell) as probe:
        # the driver starts the first handover as soon as it is armed: everyone must listen
        wait_for_services(probe.node.session, cell.cell, pipeline)
        _driver(cell, arms)
        with _judged_only_in_real_time(arms, "the handovers"):
            probe.wait_for(lambda tr: len(tr.events_of("handover_end")) >= 2, 150.0, "two handovers' ends")
            ends = probe.trace.events_of("handover_end")[:2]
            assert [e.detail["succeeded"] for e in ends] == [True, True], [e.detail for e in ends]
            starts = {e.detail["index"]: e.stamp for e in probe.trace.events_of("handover_start")}
            for end in ends:
                hands = [np.array(s.hands.left) for _, s in probe.trace.states
                         if starts[end.detail["index"]] <= s.stamp <= end.stamp]
                # the stream moved the arms (a receiver on the wall clock may otherwise take the
                # object before arms on a slow franky-sim have moved)
                assert max(np.linalg.norm(h - hands[0]) for h in hands) > 0.01
