"""Simulation speed: wall time per simulated second at the 1 kHz physics rate, the arms'
joint generator included.

Scenarios (each run ``SIM_SECONDS`` simulated seconds, ``REPEATS`` times, median kept):
- ``free_arms``: grippers open, the object lies on the floor; arms follow a sinusoid.
  No hand is in contact with the object.
- ``hold_press``: dishes (1.61 kg) held by both hands, fingertips on its sides.
- ``hold_pinch``: book pinched at both edges, finger pads squeezing at 70 N.
- ``transfer``: stool held by both robot hands *and* both receiver palms (4 welds).

Writes bench/results/sim.json. Run: .venv/bin/python bench/bench_sim.py
"""

from __future__ import annotations


import json
import statistics
import time
from collections.abc import Callable

import mujoco
import numpy as np

from shared.sim import SimConfig, Simulator
from shared.receiver_palm import RECEIVER_PALM_HALF_M
from common import write_results

SIM_SECONDS = 10.0
REPEATS = 3
CONTROL_PERIOD_S = 0.01  # a 100 Hz command loop: one step() call per command


def _free_arms(sim: Simulator) -> Callable[[float], None]:
    start = sim.reset("dishes")
    sim.apply_command(start.q, [0.08, 0.08])
    sim.step(1.5)  # let the object fall and settle on the floor

    def command(t_s: float) -> None:
        q = start.q.copy()
        q[[0, 7]] += 0.1 * np.sin(2 * np.pi * 0.5 * t_s)
        q[[3, 10]] += 0.1 * np.sin(2 * np.pi * 0.3 * t_s)
        sim.apply_command(q, [0.08, 0.08])

    return command


def _hold(name: str) -> Callable[[Simulator], Callable[[float], None]]:
    def setup(sim: Simulator) -> Callable[[float], None]:
        start = sim.reset(name)
        return lambda t_s: sim.apply_command(start.q, [0.0, 0.0])

    return setup


def _transfer(sim: Simulator) -> Callable[[float], None]:
    start = sim.reset("stool")
    center, y = start.object_pos_m, sim.obj.half_extents_m[1] + RECEIVER_PALM_HALF_M[1] + 0.002
    sim.set_receiver_hands(center + [0.09, -y, 0.0], center + [0.09, y, 0.0])
    sim.step(0.05)
    if not sim.state().receiver_holds:
        raise RuntimeError("transfer scenario: the receiver did not take hold")
    return lambda t_s: sim.apply_command(start.q, [0.0, 0.0])


SCENARIOS: dict[str, Callable[[Simulator], Callable[[float], None]]] = {
    "free_arms": _free_arms,
    "hold_press": _hold("dishes"),
    "hold_pinch": _hold("book"),
    "transfer": _transfer,
}


def _measure(sim: Simulator, setup: Callable[[Simulator], Callable[[float], None]]) -> dict[str, float]:
    walls, contacts = [], []
    for _ in range(REPEATS):
        command = setup(sim)
        steps = round(SIM_SECONDS / CONTROL_PERIOD_S)
        start = time.perf_counter()
        for k in range(steps):
            command(k * CONTROL_PERIOD_S)
            sim.step(CONTROL_PERIOD_S)
            contacts.append(sim.data.ncon)
        walls.append(time.perf_counter() - start)
    wall_per_sim_s = statistics.median(walls) / SIM_SECONDS
    return {
        "wall_s_per_sim_s": wall_per_sim_s,
        "real_time_factor": 1.0 / wall_per_sim_s,
        "mean_contacts": float(np.mean(contacts)),
        "object_dropped": bool(sim.state().object_dropped),
    }


def main() -> dict[str, object]:
    sim = Simulator(SimConfig(command_period_s=CONTROL_PERIOD_S))
    results: dict[str, object] = {
        "mujoco": mujoco.__version__,
        "physics_rate_hz": 1.0 / sim.config.timestep_s,
        "control_period_s": CONTROL_PERIOD_S,
        "sim_seconds": SIM_SECONDS,
        "repeats": REPEATS,
        "scenarios": {name: _measure(sim, setup) for name, setup in SCENARIOS.items()},
    }
    write_results("sim", results)
    return results


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
