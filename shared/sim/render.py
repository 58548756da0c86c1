"""Offscreen pictures of the simulated cell: PNG snapshots and frame sequences.

Headless rendering needs an OpenGL backend chosen *before* Python imports mujoco
(MuJoCo's bindings read ``MUJOCO_GL`` at import): run with ``MUJOCO_GL=egl`` (Debian
packages libegl1, libegl-mesa0, libgl1-mesa-dri; GPU-less Mesa works) or
``MUJOCO_GL=osmesa`` (libosmesa6). Without one, rendering raises RenderError and the
simulation itself is unaffected.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

import mujoco
import numpy as np
from PIL import Image

from shared.errors import HandoverError
from shared.mocap.figure import Segment, segment_rgba
from shared.sim.scene import CAMERAS
from shared.sim.simulator import Simulator


class RenderError(HandoverError):
    """No usable OpenGL backend, or a bad camera / output request."""


def make_renderer(model: mujoco.MjModel, width: int, height: int, *, multisample: bool = True) -> mujoco.Renderer:
    """An offscreen renderer; ``multisample`` False draws without anti-aliasing, about 2.5x
    faster in software GL (the setting is read once, when the GL context is made)."""
    samples = model.vis.quality.offsamples
    try:
        if not multisample:
            model.vis.quality.offsamples = 0
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # backends fail with ImportError, RuntimeError or GL errors
        raise RenderError(
            f"cannot create an offscreen OpenGL context ({exc}); set MUJOCO_GL=egl or MUJOCO_GL=osmesa "
            "before starting Python and install libegl1 + libgl1-mesa-dri (egl) or libosmesa6 (osmesa)"
        ) from exc
    finally:
        model.vis.quality.offsamples = samples


def check_request(camera: str, width: int, height: int) -> None:
    if camera not in CAMERAS:
        raise RenderError(f"unknown camera {camera!r}; valid: {', '.join(CAMERAS)}")
    if not (16 <= width <= 1920 and 16 <= height <= 1080):
        raise RenderError(f"image size {width}x{height} outside 16x16 .. 1920x1080")


def draw_figure(scene: mujoco.MjvScene, segments: Sequence[Segment]) -> None:
    """Add the receiver figure to an updated scene as decoration: drawn, never simulated."""
    for segment in segments:
        if scene.ngeom >= scene.maxgeom:
            return
        geom = scene.geoms[scene.ngeom]
        rgba = np.array(segment_rgba(segment.name), dtype=np.float32)
        if np.allclose(segment.start, segment.end):
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.array([segment.radius_m, 0, 0]),
                                segment.start, np.eye(3).flatten(), rgba)
        else:
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3),
                                np.eye(3).flatten(), rgba)
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, segment.radius_m, segment.start, segment.end)
        scene.ngeom += 1


def _frame(renderer: mujoco.Renderer, sim: Simulator, camera: str, figure: Sequence[Segment] = ()) -> np.ndarray:
    renderer.update_scene(sim.data, camera=camera)
    draw_figure(renderer.scene, figure)
    return renderer.render()


def render_snapshot(sim: Simulator, path: Path, *, width: int = 640, height: int = 480, camera: str = "front",
                    figure: Sequence[Segment] = ()) -> Path:
    """Write the current state of ``sim`` (and the receiver ``figure``) as a PNG seen from ``camera``."""
    check_request(camera, width, height)
    renderer = make_renderer(sim.model, width, height)
    try:
        pixels = _frame(renderer, sim, camera, figure)
    finally:
        renderer.close()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(pixels).save(path, format="PNG")
    return path


class FrameRecorder:
    """Collect frames of a running simulation; save them as numbered PNGs or a GIF.

    ``out_path`` ending in ``.gif`` gives one animated GIF (frames kept in memory until
    ``close``); any other path is a folder receiving ``frame_00000.png``... as they come.
    """

    def __init__(
        self,
        sim: Simulator,
        out_path: Path,
        *,
        width: int = 640,
        height: int = 480,
        camera: str = "front",
        fps: float = 25.0,
    ) -> None:
        check_request(camera, width, height)
        if not 1.0 <= fps <= 60.0:
            raise RenderError(f"fps={fps} outside [1, 60]")
        self._sim, self._camera, self._fps = sim, camera, fps
        self._size = (width, height)
        self._out = Path(out_path)
        self._as_gif = self._out.suffix.lower() == ".gif"
        (self._out.parent if self._as_gif else self._out).mkdir(parents=True, exist_ok=True)
        self._renderer = make_renderer(sim.model, width, height)
        self._renderer_model = sim.model
        self._gif_frames: list[Image.Image] = []
        self.frames = 0

    def capture(self, figure: Sequence[Segment] = ()) -> None:
        """Render the simulation as it is now (with the receiver ``figure``) and append the frame."""
        if self._sim.model is not self._renderer_model:  # reset() switched objects
            self._renderer.close()
            self._renderer = make_renderer(self._sim.model, *self._size)
            self._renderer_model = self._sim.model
        image = Image.fromarray(_frame(self._renderer, self._sim, self._camera, figure))
        if self._as_gif:
            self._gif_frames.append(image)
        else:
            image.save(self._out / f"frame_{self.frames:05d}.png", format="PNG")
        self.frames += 1

    def close(self) -> Path:
        """Release the GL context and write the GIF (if any); returns the output path."""
        self._renderer.close()
        if self._as_gif and self._gif_frames:
            first, *rest = self._gif_frames
            first.save(self._out, save_all=True, append_images=rest, duration=round(1000 / self._fps), loop=0)
            self._gif_frames.clear()
        return self._out

    def __enter__(self) -> FrameRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
