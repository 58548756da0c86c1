"""Offscreen rendering: PNG snapshots and frame sequences (skipped without an OpenGL backend).

MuJoCo picks its GL backend when Python imports it, so rendering runs in a child
process started with MUJOCO_GL set; the physics tests in this process never need GL.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from PIL import Image

NO_GL_EXIT = 3
_SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path

    try:  # a broken backend (e.g. MUJOCO_GL=osmesa without libOSMesa) fails mujoco's import itself
        import mujoco  # noqa: F401
    except Exception as exc:
        print(exc, file=sys.stderr)
        sys.exit({no_gl})
    from shared.sim import Simulator
    from shared.sim.render import FrameRecorder, RenderError, render_snapshot

    out = Path(sys.argv[1])
    sim = Simulator()
    sim.reset("book")
    try:
        render_snapshot(sim, out / "snap.png", width=160, height=120, camera="front")
    except RenderError as exc:
        print(exc, file=sys.stderr)
        sys.exit({no_gl})
    with FrameRecorder(sim, out / "clip.gif", width=96, height=72, camera="side") as gif:
        for _ in range(3):
            sim.step(0.1)
            gif.capture()
    with FrameRecorder(sim, out / "frames", width=96, height=72, camera="top") as pngs:
        pngs.capture()
        pngs.capture()
    """
).format(no_gl=NO_GL_EXIT)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("render")
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    env.pop("PYOPENGL_PLATFORM", None)
    repo = Path(__file__).resolve().parents[2]
    proc = subprocess.run(
        [sys.executable, "-c", _SCRIPT, str(out)], cwd=repo, env=env, capture_output=True, text=True, timeout=120
    )
    if proc.returncode == NO_GL_EXIT:
        pytest.skip(f"no OpenGL backend for MUJOCO_GL={env['MUJOCO_GL']}: {proc.stderr.strip()[-300:]}")
    assert proc.returncode == 0, proc.stderr
    return out


def test_snapshot_is_a_non_empty_png_of_the_scene(rendered: Path) -> None:
    image = Image.open(rendered / "snap.png")
    assert image.format == "PNG"
    assert image.size == (160, 120)
    pixels = image.convert("L").getextrema()
    assert pixels[1] - pixels[0] > 50  # not a blank frame


def test_recorders_write_a_gif_and_numbered_pngs(rendered: Path) -> None:
    gif = Image.open(rendered / "clip.gif")
    assert gif.n_frames == 3
    assert sorted(p.name for p in (rendered / "frames").iterdir()) == ["frame_00000.png", "frame_00001.png"]
