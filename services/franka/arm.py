"""One arm's franky connections: the joint stream and the hand, each in its own thread.

The thin I/O around the pure steps (``ArmLimiter``, ``GripperCommander``): read the
measured state, step the limiter (one for the cell, shared by the arms' threads:
``CellStream``; a slow-down acts on both arms alike), stream ``JointVelocityMotion(velocity, short
duration, asynchronous=True)`` (a velocity feed-forward plus a position correction:
it tracks within milliseconds; re-targeting a ``JointMotion`` every cycle lags by
tens to hundreds of ms). Any franky error ends the connection: it is reported,
retried with a doubling back-off, and on reconnect the limiter restarts from the
measured q with every older command forgotten.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from shared.errors import ConfigError
from shared.franka import ArmLimiter, FrankaConfig, GripAction, GripperCommander, LimiterCounts, Setpoint
from shared.robot.franka_limits import FrankaLimits, FrankaModel, parse_arm_urdf

LOG = logging.getLogger("handover.franka")
Report = Callable[[str, dict], None]  # (event kind, detail)
_GRIPPER_PERIOD_S = 0.02
_BRAKE_S = 1.0  # longest a shutdown waits for an arm to come to rest (at half the limits: < 0.3 s)


@dataclass(frozen=True)
class ArmReading:
    """The newest measurement of one arm and the setpoint streamed for it."""

    time_s: float
    q: np.ndarray
    dq: np.ndarray
    setpoint: Setpoint


@dataclass(frozen=True)
class HandReading:
    width_m: float
    grasped: bool


class _Backoff:
    def __init__(self, config: FrankaConfig) -> None:
        self._min_s, self._max_s = config.reconnect_min_s, config.reconnect_max_s
        self.delay_s = self._min_s
        self.attempts = 0

    def failed(self) -> float:
        delay_s, self.delay_s = self.delay_s, min(2.0 * self.delay_s, self._max_s)
        self.attempts += 1
        return delay_s

    def succeeded(self) -> None:
        self.delay_s, self.attempts = self._min_s, 0


def connected_limits(robot, model: FrankaModel, table: FrankaLimits) -> FrankaLimits:
    """The configured model's limits (``table``, Franka's datasheet), narrowed by what the
    connected robot serves (its URDF) and by franky's own caps; ConfigError when the robot
    is another model. franky 2.0 caps joint velocity, acceleration and jerk at the Panda's
    whatever the arm (it reports them as the robot's limits, and refuses values above
    them), so on an FR3 its velocity cap (2.175/2.61 rad/s) and its j2 acceleration cap
    (7.5 rad/s^2) bind, the FR3's own acceleration (10 rad/s^2) and jerk elsewhere. franky's
    motion generator is then set to exactly these limits, so it never shapes one joint
    differently from the driver's reference (a joint clipped alone bends the hands' path)."""
    urdf = parse_arm_urdf(robot.model_urdf)
    if urdf.model is not None and urdf.model is not model:
        raise ConfigError(f"the arm at {robot.fci_hostname} is a {urdf.model.value}, but robot.model is "
                          f"{model.value}: set robot.model so kinematics and limits match the arm")
    limits = table.narrowed(lower=urdf.lower, upper=urdf.upper,
                            velocity=np.minimum(urdf.velocity, np.asarray(robot.joint_velocity_limit.get())),
                            acceleration=np.asarray(robot.joint_acceleration_limit.get()),
                            jerk=np.asarray(robot.joint_jerk_limit.get()))
    robot.joint_velocity_limit.set(limits.velocity_rad_s)
    robot.joint_acceleration_limit.set(limits.acceleration_rad_s2)
    robot.joint_jerk_limit.set(limits.jerk_rad_s3)
    return limits


class CellStream:
    """The cell's one ``ArmLimiter`` (every arm on one reference and timeline) behind a lock:
    the bus side offers whole commands, each arm's thread steps its own arm."""

    def __init__(self, limits: FrankaLimits, config: FrankaConfig, arms: int) -> None:
        self._lock = threading.Lock()
        self.limiter = ArmLimiter(limits, config.limiter, arms=arms)

    def offer(self, target: object, received_s: float) -> bool:
        """A new joint target (7 per arm), from any thread; False while an arm is not seeded."""
        with self._lock:
            return self.limiter.command(target, received_s)

    def counts(self, arm: int) -> LimiterCounts:
        return self.limiter.counts[arm]

    def seed(self, arm: int, q: np.ndarray, now_s: float, limits: FrankaLimits) -> None:
        with self._lock:
            self.limiter.reset(q, now_s, arm=arm, limits=limits)

    def lose(self, arm: int) -> None:
        with self._lock:
            self.limiter.lose(arm)

    def step(self, arm: int, now_s: float, q: np.ndarray) -> Setpoint:
        with self._lock:
            return self.limiter.step(now_s, q, arm=arm)

    def release(self) -> None:
        with self._lock:
            self.limiter.release()


class ArmLink:
    """The joint stream of one arm (``run`` is the thread's body), arm ``index`` of ``stream``."""

    def __init__(self, side: str, host: str, model: FrankaModel, limits: FrankaLimits,
                 config: FrankaConfig, report: Report, stream: CellStream, index: int) -> None:
        self.side, self.host, self.model = side, host, model
        self.config = config
        self._table = limits
        self._report = report
        self._stream = stream
        self._index = index
        self._reading: ArmReading | None = None
        self.connected = threading.Event()
        self.fault: Exception | None = None
        self.overruns = 0
        self.cpu_s = 0.0  # CPU time of this arm's stream thread [s]
        self._cpu0_s = 0.0

    @property
    def counts(self) -> LimiterCounts:
        return self._stream.counts(self._index)

    def reading(self) -> ArmReading | None:
        """The newest measurement, or None while disconnected."""
        return self._reading if self.connected.is_set() else None

    def run(self, stop: threading.Event) -> None:
        import franky

        backoff = _Backoff(self.config)
        realtime = franky.RealtimeConfig.Enforce if self.config.realtime == "enforce" else franky.RealtimeConfig.Ignore
        self._cpu0_s = time.thread_time()
        while not stop.is_set():
            try:
                robot = franky.Robot(self.host, realtime_config=realtime)
                if robot.has_errors:
                    robot.recover_from_errors()
                limits = connected_limits(robot, self.model, self._table)
                self._seed(robot, limits)
                self._report("franka_connection", {"arm": self.side, "host": self.host, "connected": True,
                                                   "attempts": backoff.attempts})
                backoff.succeeded()
                self._stream_to(robot, stop, franky)
            except ConfigError as error:
                self.fault = error
                self._report("franka_fault", {"arm": self.side, "error": str(error)})
                return
            except Exception as error:  # franky raises its own types, all plain Exceptions
                was_connected = self.connected.is_set()
                self.connected.clear()
                self._stream.lose(self._index)
                delay_s = backoff.failed()
                if was_connected or backoff.attempts == 1:
                    LOG.warning("%s arm at %s: %s; retrying every %.1f-%.1f s", self.side, self.host,
                                error, self.config.reconnect_min_s, self.config.reconnect_max_s)
                    self._report("franka_connection", {"arm": self.side, "host": self.host, "connected": False,
                                                       "error": type(error).__name__})
                stop.wait(delay_s)
        self.connected.clear()

    def _seed(self, robot, limits: FrankaLimits) -> None:
        self._reading = None
        self._stream.seed(self._index, np.array(robot.state.q), time.monotonic(), limits)
        self.connected.set()

    def _stream_to(self, robot, stop: threading.Event, franky) -> None:
        duration = franky.Duration(max(1, round(1000 * self.config.motion_duration_s)))
        period_s = self.config.period_s
        deadline_s = time.monotonic()
        while not stop.is_set():
            state = robot.state
            q, dq = np.array(state.q), np.array(state.dq)
            now_s = time.monotonic()
            setpoint = self._stream.step(self._index, now_s, q)
            robot.move(franky.JointVelocityMotion(setpoint.velocity, duration=duration), asynchronous=True)
            self._reading = ArmReading(now_s, q, dq, setpoint)
            self.cpu_s = time.thread_time() - self._cpu0_s
            deadline_s += period_s
            wait_s = deadline_s - time.monotonic()
            if wait_s > 0:
                stop.wait(wait_s)
            elif wait_s < -period_s:
                deadline_s = time.monotonic()
                self.overruns += 1
        self._brake(robot, franky, duration)

    def _brake(self, robot, franky, duration) -> None:
        """On shutdown: let the limiter bring the arm to rest, then end the motion."""
        self._stream.release()
        deadline_s = time.monotonic() + _BRAKE_S
        while time.monotonic() < deadline_s:
            q = np.array(robot.state.q)
            setpoint = self._stream.step(self._index, time.monotonic(), q)
            robot.move(franky.JointVelocityMotion(setpoint.velocity, duration=duration), asynchronous=True)
            if setpoint.stopped:
                break
            time.sleep(self.config.period_s)
        robot.join_motion(timeout=1.0)


class HandLink:
    """One Franka Hand (``run`` is the thread's body): moves and grasps, width, holding."""

    def __init__(self, side: str, host: str, config: FrankaConfig, report: Report) -> None:
        self.side, self.host = side, host
        self.config = config
        self._report = report
        self._lock = threading.Lock()
        self.commander = GripperCommander(config.gripper)
        self._reading: HandReading | None = None
        self.connected = threading.Event()
        self.failed_orders = 0

    def target(self, opening_m: float) -> None:
        with self._lock:
            self.commander.target(opening_m)

    def reading(self) -> HandReading | None:
        return self._reading if self.connected.is_set() else None

    def run(self, stop: threading.Event) -> None:
        import franky

        backoff = _Backoff(self.config)
        while not stop.is_set():
            try:
                gripper = franky.Gripper(self.host)
                with self._lock:
                    self.commander.forget()
                self.connected.set()
                backoff.succeeded()
                self._serve(gripper, stop)
            except Exception as error:
                if self.connected.is_set() or backoff.attempts == 0:
                    self._report("franka_connection", {"arm": self.side, "host": self.host, "hand": True,
                                                       "connected": False, "error": type(error).__name__})
                self.connected.clear()
                stop.wait(backoff.failed())
        self.connected.clear()

    def _serve(self, gripper, stop: threading.Event) -> None:
        """Poll the hand and run each order to its end in this thread: franky's blocking
        calls release the GIL, and unlike its ``*_async`` futures they raise when the hand
        goes away instead of leaving a waiter behind."""
        drive = self.config.gripper
        while not stop.is_set():
            state = gripper.state
            self._reading = HandReading(float(state.width), bool(state.is_grasped))
            with self._lock:
                order = self.commander.next_order(measured_m=float(state.width), grasped=bool(state.is_grasped),
                                                  busy=False)
            if order is not None and order.action is GripAction.GRASP:
                done = gripper.grasp(order.width_m, drive.speed_mps, drive.force_n,
                                     epsilon_inner=0.005, epsilon_outer=drive.grasp_epsilon_m)
            elif order is not None:
                # opening lets go at once: say so now, not when the fingers have arrived
                self._reading = HandReading(float(state.width), False)
                done = gripper.move(order.width_m, drive.speed_mps)
            if order is not None and not done:
                self.failed_orders += 1
            stop.wait(_GRIPPER_PERIOD_S)
