"""Video rendering cost: why the sim renders off its control loop, without shadows.

Measures, at 640x480 from the ``overview`` camera with the receiver figure drawn:
- ``frame_ms``: one offscreen frame (update the scene + render), with shadows and
  anti-aliasing, with anti-aliasing only, and plain as the video draws it;
- ``background``: ``BackgroundVideo`` fed at 20 fps for ``SECONDS`` of simulated cell
  time in real time, as the sim service does: how long ``capture`` takes in the loop
  (must be far below the 20 ms control period), how many snapshots were still queued
  at the end, and how long ``close`` took to draw them.

Needs offscreen GL: MUJOCO_GL=egl (set here when unset). Writes bench/results/video.json.
Run: .venv/bin/python bench/bench_video.py
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402

from common import write_results  # noqa: E402
from shared.mocap.figure import Stance, figure_segments  # noqa: E402
from shared.sim import Simulator  # noqa: E402
from shared.sim.render import draw_figure, make_renderer  # noqa: E402
from shared.sim.video import BackgroundVideo  # noqa: E402

FRAMES = 20
SECONDS = 5.0
FPS = 20.0
HANDS = ([0.62, -0.12, 1.0], [0.62, 0.12, 1.0])


def frame_ms(sim: Simulator, shadows: bool, multisample: bool) -> float:
    renderer = make_renderer(sim.model, 640, 480, multisample=multisample)
    figure = figure_segments(Stance(), *HANDS)
    times = []
    try:
        for _ in range(FRAMES):
            sim.step(0.02)
            start = time.perf_counter()
            renderer.update_scene(sim.data, camera="overview")
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = int(shadows)
            draw_figure(renderer.scene, figure)
            renderer.render()
            times.append(time.perf_counter() - start)
    finally:
        renderer.close()
    return round(1000 * statistics.median(times), 2)


def background(sim: Simulator) -> dict:
    figure = figure_segments(Stance(), *HANDS)
    with tempfile.TemporaryDirectory() as folder:
        video = BackgroundVideo(sim, Path(folder) / "bench.mp4", fps=FPS)
        captures = []
        period_s, ticks = 0.02, int(SECONDS / 0.02)
        next_s = time.monotonic()
        for tick in range(ticks):
            sim.step(period_s)
            if tick % round(1 / (FPS * period_s)) == 0:
                start = time.perf_counter()
                video.capture(figure)
                captures.append(time.perf_counter() - start)
            next_s += period_s
            time.sleep(max(0.0, next_s - time.monotonic()))
        queued = video.pending
        start = time.perf_counter()
        video.close()
        return {"captured": len(captures), "drawn": video.frames,
                "capture_ms_p50": round(1000 * statistics.median(captures), 3),
                "capture_ms_max": round(1000 * max(captures), 3),
                "queued_at_end": queued, "close_s": round(time.perf_counter() - start, 2)}


def main() -> None:
    sim = Simulator()
    sim.reset("book")
    sim.set_receiver_hands(*HANDS)
    results = {"frame_ms": {"shadows_multisample": frame_ms(sim, True, True),
                            "multisample": frame_ms(sim, False, True),
                            "plain (the video's)": frame_ms(sim, False, False)},
               "background": background(sim), "size": [640, 480], "fps": FPS, "seconds": SECONDS}
    print(write_results("video", results))


if __name__ == "__main__":
    main()
