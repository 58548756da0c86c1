"""Videos of the running cell that never slow the physics down.

Software OpenGL draws a 640x480 frame of the cell in tens of milliseconds, too slow
to do inside a 50 Hz control loop (and that is without shadows and anti-aliasing,
which multiply the cost several times over; bench/bench_video.py). So the loop only takes a *snapshot* (joint
positions and mocap poses, a few hundred bytes, plus the receiver figure's
segments) at the video rate, and a worker thread with its own GL context and its
own ``MjData`` poses the model and renders it; MuJoCo releases the GIL while it
draws. The video therefore shows the cell at the rate asked for, however late
the pictures are drawn; ``close`` draws what is still queued.

Outputs: ``.mp4`` (H.264 through PyAV, the FFmpeg bindings, streamed to disk),
``.gif`` (palette frames kept until ``close``: for short clips) or a folder of
numbered PNGs.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from shared.mocap.figure import Segment
from shared.sim.render import RenderError, check_request, draw_figure, make_renderer
from shared.sim.simulator import Simulator

LOG = logging.getLogger("handover.sim.video")
VIDEO_SUFFIXES = (".mp4", ".gif")


class FrameSink:
    """Where frames go: an MP4 stream, a GIF written at close, or numbered PNGs."""

    def __init__(self, path: Path, *, fps: float, width: int, height: int) -> None:
        self.path, self.fps = Path(path), fps
        self._kind = self.path.suffix.lower() if self.path.suffix.lower() in VIDEO_SUFFIXES else "png"
        (self.path.parent if self._kind != "png" else self.path).mkdir(parents=True, exist_ok=True)
        self._gif: list[Image.Image] = []
        self._count = 0
        if self._kind == ".mp4":
            import av

            self._container = av.open(str(self.path), mode="w")
            codec = "libx264" if "libx264" in av.codecs_available else "mpeg4"
            self._stream = self._container.add_stream(codec, rate=round(fps))
            self._stream.width, self._stream.height, self._stream.pix_fmt = width, height, "yuv420p"
            self._frame_type = av.VideoFrame

    def add(self, pixels: np.ndarray) -> None:
        if self._kind == ".mp4":
            frame = self._frame_type.from_ndarray(pixels, format="rgb24")
            for packet in self._stream.encode(frame):
                self._container.mux(packet)
        elif self._kind == ".gif":
            self._gif.append(Image.fromarray(pixels).quantize(colors=255))
        else:
            Image.fromarray(pixels).save(self.path / f"frame_{self._count:05d}.png", format="PNG")
        self._count += 1

    def close(self) -> Path:
        if self._kind == ".mp4":
            for packet in self._stream.encode():
                self._container.mux(packet)
            self._container.close()
        elif self._kind == ".gif" and self._gif:
            first, *rest = self._gif
            first.save(self.path, save_all=True, append_images=rest, duration=round(1000 / self.fps), loop=0)
            self._gif.clear()
        return self.path


@dataclass(frozen=True)
class Snapshot:
    """Enough of the simulation to draw it again: which model, and where everything was."""

    model: mujoco.MjModel
    qpos: np.ndarray
    mocap_pos: np.ndarray
    mocap_quat: np.ndarray
    figure: tuple[Segment, ...]


class BackgroundVideo:
    """``capture`` in the control loop (cheap), rendering and encoding on a worker thread."""

    def __init__(self, sim: Simulator, out_path: Path, *, width: int = 640, height: int = 480,
                 camera: str = "overview", fps: float = 20.0) -> None:
        check_request(camera, width, height)
        if not 1.0 <= fps <= 60.0:
            raise RenderError(f"fps={fps} outside [1, 60]")
        self._sim, self._camera, self._size = sim, camera, (width, height)
        self._sink = FrameSink(out_path, fps=fps, width=width, height=height)
        self._queue: queue.Queue[Snapshot | None] = queue.Queue()
        self._ready = threading.Event()
        self._error: Exception | None = None
        self._abandon = threading.Event()
        self.frames = 0
        self._worker = threading.Thread(target=self._render_all, name="sim-video", daemon=True)
        self._worker.start()
        self._ready.wait(timeout=60.0)
        if self._error is not None:
            raise self._error

    @property
    def pending(self) -> int:
        """Snapshots taken but not drawn yet."""
        return self._queue.qsize()

    def capture(self, figure: Sequence[Segment] = ()) -> None:
        """Queue the simulation as it is now (and the receiver figure to draw into it)."""
        data = self._sim.data
        self._queue.put(Snapshot(self._sim.model, data.qpos.copy(), data.mocap_pos.copy(),
                                 data.mocap_quat.copy(), tuple(figure)))

    def _render_all(self) -> None:
        renderers: dict[int, tuple[mujoco.Renderer, mujoco.MjData]] = {}
        try:
            renderers[id(self._sim.model)] = (make_renderer(self._sim.model, *self._size, multisample=False), mujoco.MjData(self._sim.model))
        except RenderError as error:
            self._error = error
            self._ready.set()
            return
        self._ready.set()
        try:
            while (snapshot := self._queue.get()) is not None and not self._abandon.is_set():
                key = id(snapshot.model)
                if key not in renderers:  # reset() switched objects: another compiled model
                    renderers[key] = (make_renderer(snapshot.model, *self._size, multisample=False), mujoco.MjData(snapshot.model))
                renderer, data = renderers[key]
                data.qpos[:], data.mocap_pos[:], data.mocap_quat[:] = snapshot.qpos, snapshot.mocap_pos, snapshot.mocap_quat
                mujoco.mj_kinematics(snapshot.model, data)
                mujoco.mj_camlight(snapshot.model, data)
                renderer.update_scene(data, camera=self._camera)
                renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0  # 4x the cost in software GL
                draw_figure(renderer.scene, snapshot.figure)
                self._sink.add(renderer.render())
                self.frames += 1
        except Exception as error:  # a failing encoder must not take the simulation down
            LOG.error("video stopped after %d frames: %s", self.frames, error)
        finally:
            for renderer, _ in renderers.values():
                renderer.close()

    def close(self, timeout_s: float = 120.0) -> Path:
        """Draw what is queued (at most ``timeout_s``), finish the file; returns its path."""
        self._queue.put(None)
        self._worker.join(timeout=timeout_s)
        if self._worker.is_alive():
            LOG.warning("video: %d snapshots left undrawn after %.0f s", self.pending, timeout_s)
            self._abandon.set()
            self._worker.join(timeout=10.0)
        return self._sink.close()
