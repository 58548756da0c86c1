"""The receiver drawn as a person, and videos rendered off the control loop (needs offscreen GL).

Like test_sim_render, the rendering runs in a child process started with MUJOCO_GL=egl.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from shared.mocap.figure import Stance, figure_segments
from shared.mocap.figure import SHIRT_RGBA

NO_GL_EXIT = 3
HANDS = ([0.62, -0.12, 1.0], [0.62, 0.12, 1.0])
_SCRIPT = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path

    try:
        import mujoco  # noqa: F401
    except Exception as exc:
        print(exc, file=sys.stderr)
        sys.exit({no_gl})
    from shared.mocap.figure import Stance, figure_segments
    from shared.sim import Simulator
    from shared.sim.render import RenderError, render_snapshot
    from shared.sim.video import BackgroundVideo

    out, hands = Path(sys.argv[1]), {hands}
    sim = Simulator()
    sim.reset("book")
    sim.set_receiver_hands(*hands)
    sim.step(0.02)
    figure = figure_segments(Stance(1.8), *hands)
    try:
        render_snapshot(sim, out / "plain.png", camera="overview")
    except RenderError as exc:
        print(exc, file=sys.stderr)
        sys.exit({no_gl})
    render_snapshot(sim, out / "person.png", camera="overview", figure=figure)
    video = BackgroundVideo(sim, out / "clip.mp4", fps=20)
    for _ in range(12):
        sim.step(0.05)
        video.capture(figure)
    video.close()
    print(json.dumps({{"frames": video.frames}}))
    """
)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("video")
    script = _SCRIPT.format(no_gl=NO_GL_EXIT, hands=HANDS)
    result = subprocess.run([sys.executable, "-c", script, str(out)], env={**os.environ, "MUJOCO_GL": "egl"},
                            capture_output=True, text=True, timeout=300, cwd=Path(__file__).resolve().parents[2])
    if result.returncode == NO_GL_EXIT:
        pytest.skip(f"no offscreen OpenGL (MUJOCO_GL=egl): {result.stderr.strip()[-300:]}")
    assert result.returncode == 0, result.stderr[-3000:]
    assert json.loads(result.stdout.strip().splitlines()[-1]) == {"frames": 12}
    return out


def _shirt_pixels(path: Path) -> int:
    """Pixels of the shirt's hue: shaded, its brightness varies, but blue stays well above red
    (the grey-blue sky and the grey arms stay within 35 of it)."""
    pixels = np.asarray(Image.open(path).convert("RGB"), dtype=int)
    red, green, blue = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    assert SHIRT_RGBA[2] - SHIRT_RGBA[0] > 0.4  # the colour this test looks for
    return int(np.count_nonzero((blue > red + 40) & (blue > green + 15) & (blue > 50)))


def test_the_person_is_drawn_into_the_render(rendered: Path) -> None:
    plain, person = _shirt_pixels(rendered / "plain.png"), _shirt_pixels(rendered / "person.png")
    assert plain < 200 and person > 5000, (plain, person)
    assert Image.open(rendered / "person.png").size == (640, 480)


def test_background_video_keeps_every_captured_frame(rendered: Path) -> None:
    import av

    with av.open(str(rendered / "clip.mp4")) as container:
        stream = container.streams.video[0]
        frames = [frame.to_ndarray(format="rgb24") for frame in container.decode(stream)]
    assert len(frames) == 12 and frames[0].shape == (480, 640, 3)


def test_figure_follows_the_hands_and_scales_with_height() -> None:
    short = {s.name: s for s in figure_segments(Stance(1.55), *HANDS)}
    tall = {s.name: s for s in figure_segments(Stance(1.95), *HANDS)}
    for side, hand in zip(("left", "right"), HANDS):
        np.testing.assert_allclose(short[f"{side}_forearm"].end, hand)
        # the arm is connected: shoulder -> elbow -> hand
        np.testing.assert_allclose(short[f"{side}_upper_arm"].end, short[f"{side}_forearm"].start)
        upper = np.linalg.norm(tall[f"{side}_upper_arm"].end - tall[f"{side}_upper_arm"].start)
        assert upper == pytest.approx(0.186 * 1.95)
    assert tall["head"].start[2] > short["head"].start[2] + 0.3
    assert short["left_leg"].end[2] == pytest.approx(0.039 * 1.55)
    assert short["left_upper_arm"].end[1] < HANDS[0][1] and short["right_upper_arm"].end[1] > HANDS[1][1]
