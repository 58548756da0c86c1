"""Streaming a moving joint target to franky-sim at 120 Hz: lag and error per pattern, driver CPU.

Patterns, side by side in one run against one franky-sim FR3 (a fresh server per
pattern, so one pattern's state cannot leak into the next):
- ``driver``: the franka driver's arm link (``services.franka.arm.ArmLink``): the
  target arrives at 50 Hz as on the bus, the limiter makes a reference and
  ``JointVelocityMotion`` streams its velocity plus a position correction.
- ``velocity_direct``: ``JointVelocityMotion`` with the wave's own velocity plus a
  position correction toward it (no limiter): the pattern the driver is built on.
- ``joint_motion``: a new ``JointMotion`` toward the current target every cycle
  (asynchronous): the pattern the driver avoids.

The target is a 0.5 Hz sine of 0.15 rad on joints 1 and 4 around the default pose.
Lag is the time shift that best aligns the measured joints with the target; error
is the largest deviation at zero shift and at that lag, after a 1 s settling time.
``cpu_fraction`` is the driver stream thread's CPU time over wall time (``driver``
only; one arm). franky-sim runs in its own process; on a shared machine its 1 kHz
loop falls behind real time (``sim_realtime_factor`` < 1, ``sim_reanchored``: times it
fell more than 50 ms behind), and a simulated arm that moves slower than the wall clock
shows as lag and error here, not the driver's: read the patterns against each other
and against that factor.

Writes bench/results/franka.json. Run: .venv/bin/python bench/bench_franka.py [--seconds S]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from common import write_results

HOST = "127.0.0.30"
RATE_HZ = 120.0
AMPLITUDE = np.array([0.15, 0.0, 0.0, 0.15, 0.0, 0.0, 0.0])
FREQUENCY_HZ = 0.5
GAIN_PER_S = 20.0


class Sim:
    def __enter__(self) -> Sim:
        self.process = subprocess.Popen([sys.executable, "-m", "services.franka.simulator", "--hosts", HOST],
                                        cwd=Path(__file__).resolve().parents[1],
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if not self.process.stdout.readline():
            raise RuntimeError(f"franky-sim did not start: {self.process.stderr.read()}")
        return self

    def __exit__(self, *exc: object) -> None:
        self.process.terminate()
        _, err = self.process.communicate(timeout=10)
        words = err.split("re-anchored ")
        self.reanchored = int(words[1].split()[0]) if len(words) > 1 else None
        factor = err.split("real-time factor ")
        self.realtime_factor = float(factor[1].split()[0]) if len(factor) > 1 else None


def _wave(q0: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    phase = 2 * np.pi * FREQUENCY_HZ * t
    return q0 + AMPLITUDE * np.sin(phase), AMPLITUDE * 2 * np.pi * FREQUENCY_HZ * np.cos(phase)


def _summary(log: list[tuple[float, np.ndarray, np.ndarray]], q0: np.ndarray) -> dict:
    times = np.array([t for t, _, _ in log])
    measured = np.array([q for _, _, q in log])[:, [0, 3]]
    keep = times > 1.0
    lags = np.arange(0.0, 0.4, 0.001)
    errors = [float(np.max(np.abs(measured[keep] - np.array([_wave(q0, t - lag)[0] for t in times[keep]])[:, [0, 3]])))
              for lag in lags]
    best = int(np.argmin(errors))
    return {"lag_ms": round(1000 * lags[best], 1), "error_at_lag_rad": round(errors[best], 5),
            "error_rad": round(errors[0], 5), "cycles": len(log)}


def _paced(seconds: float, body) -> None:
    period = 1.0 / RATE_HZ
    start = next_s = time.monotonic()
    while (now := time.monotonic()) - start < seconds:
        body(now - start)
        next_s += period
        time.sleep(max(0.0, next_s - time.monotonic()))


def run_direct(seconds: float, joint_motion: bool) -> dict:
    import franky

    with Sim() as sim:
        robot = franky.Robot(HOST, realtime_config=franky.RealtimeConfig.Ignore)
        q0 = np.array(robot.state.q)
        v_max = np.asarray(robot.joint_velocity_limit.get())  # franky refuses anything faster
        log = []

        def cycle(t: float) -> None:
            target, velocity = _wave(q0, t)
            q = np.array(robot.state.q)
            if joint_motion:
                robot.move(franky.JointMotion(target.tolist(), return_when_finished=False), asynchronous=True)
            else:
                command = np.clip(velocity + GAIN_PER_S * (target - q), -v_max, v_max)
                robot.move(franky.JointVelocityMotion(command, duration=franky.Duration(50)), asynchronous=True)
            log.append((t, target, q))

        _paced(seconds, cycle)
        robot.stop()
    return {**_summary(log, q0), "sim_reanchored": sim.reanchored, "sim_realtime_factor": sim.realtime_factor}


def run_driver(seconds: float) -> dict:
    from services.franka.arm import ArmLink, CellStream
    from shared.franka import FrankaConfig
    from shared.robot.franka_limits import FrankaModel, for_model

    config = FrankaConfig(left_host=HOST, right_host="127.0.0.31", rate_hz=RATE_HZ)
    with Sim() as sim:
        stream = CellStream(for_model("fr3"), config, arms=1)
        arm = ArmLink("left", HOST, FrankaModel.FR3, for_model("fr3"), config, lambda kind, detail: None, stream, 0)
        stop = threading.Event()
        thread = threading.Thread(target=arm.run, args=(stop,), daemon=True)
        thread.start()
        if not arm.connected.wait(20.0):
            raise RuntimeError("the driver did not connect to franky-sim")
        while arm.reading() is None:
            time.sleep(0.01)
        q0 = arm.reading().q.copy()
        log = []
        bus = {"next": 0.0}
        cpu0, wall0 = arm.cpu_s, time.monotonic()

        def cycle(t: float) -> None:
            if t >= bus["next"]:  # the bus delivers targets at 50 Hz
                stream.offer(_wave(q0, t)[0], time.monotonic())
                bus["next"] += 0.02
            log.append((t, None, arm.reading().q))

        _paced(seconds, cycle)
        cpu_fraction = (arm.cpu_s - cpu0) / (time.monotonic() - wall0)
        stop.set()
        thread.join(timeout=5.0)
    return {**_summary(log, q0), "cpu_fraction": round(cpu_fraction, 4), "overruns": arm.overruns,
            "sim_reanchored": sim.reanchored, "sim_realtime_factor": sim.realtime_factor}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=5.0, help="streaming time per pattern")
    args = parser.parse_args()
    load_before = os.getloadavg()
    results = {
        "rate_hz": RATE_HZ, "seconds_per_pattern": args.seconds,
        "target": {"joints": [1, 4], "amplitude_rad": 0.15, "frequency_hz": FREQUENCY_HZ},
        "patterns": {
            "driver": run_driver(args.seconds),
            "velocity_direct": run_direct(args.seconds, joint_motion=False),
            "joint_motion": run_direct(args.seconds, joint_motion=True),
        },
        "note": "CPU shared with other work while measured; lag includes franky-sim falling behind real time",
    }
    results["load_average_1_5_15"] = {"before": [round(v, 2) for v in load_before],
                                      "after": [round(v, 2) for v in os.getloadavg()]}
    path = write_results("franka", results)
    print(path.read_text())


if __name__ == "__main__":
    main()
