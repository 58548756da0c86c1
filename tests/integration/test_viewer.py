"""``handover run viewer`` in a real browser: headless Chromium opens the page against a
running cell, and the screenshots show the arms where robot/state says they are, moving
when the robot moves.

Skips, saying why, only where no Chromium is installed (.ci/run installs Debian's).
"""

from __future__ import annotations

import signal
import time

import numpy as np
import pytest
from PIL import Image

from shared.contract import Event, RobotCommand, RobotState, decode, encode
from shared.overview_camera import OVERVIEW_CAMERA_POS_M
from shared.viewer.scene import ARM_RGB, CAMERA_FOV_RAD, VIEW_TARGET_M
from tests.browser import HeadlessChromium, find_browser
from tests.conftest import free_port, wait_for_port

pytestmark = [pytest.mark.integration, pytest.mark.slow]
WIDTH, HEIGHT = 1024, 768
PAGE_LOAD_S = 90.0
ARMS_DRAWN_PX = 5000  # both arms fill far more than this at 1024x768


def project(point: np.ndarray) -> tuple[float, float]:
    """Pixel of a world point through the viewer's initial camera (three.js pinhole)."""
    position, target = np.array(OVERVIEW_CAMERA_POS_M), np.array(VIEW_TARGET_M)
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    d = point - position
    half_height = np.tan(CAMERA_FOV_RAD / 2) * (d @ forward)
    x_ndc, y_ndc = (d @ right) / (half_height * WIDTH / HEIGHT), (d @ up) / half_height
    return (x_ndc + 1) / 2 * WIDTH, (1 - y_ndc) / 2 * HEIGHT


def arm_mask(path) -> np.ndarray:
    """Pixels of the arms' teal: lit and shaded it keeps green and blue well above red."""
    pixels = np.asarray(Image.open(path).convert("RGB"), dtype=int)
    red, green, blue = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    assert ARM_RGB[1] - ARM_RGB[0] > 0.3 and ARM_RGB[2] - ARM_RGB[0] > 0.3  # the hue looked for
    return (green > red + 50) & (blue > red + 35) & (green > 60)


def drawn_arms(browser: HeadlessChromium, path) -> np.ndarray:
    """The arm mask of the first screenshot in which the scene is drawn: software WebGL on a
    loaded machine takes seconds to load the page and the meshes, and the page fades the
    scene out while its WebSocket reconnects."""
    deadline = time.monotonic() + PAGE_LOAD_S
    while True:
        remaining_s = deadline - time.monotonic()
        assert remaining_s > 0, f"no arms drawn after {PAGE_LOAD_S} s; last screenshot {path}"
        try:
            mask = arm_mask(browser.screenshot(path, timeout_s=remaining_s))
        except TimeoutError:
            continue  # no frame came in time: the assertion above says so
        if mask.sum() >= ARMS_DRAWN_PX:
            return mask
        time.sleep(1.0)


def arm_pixels_near(mask: np.ndarray, point: np.ndarray, radius_px: int = 45) -> int:
    u, v = (int(round(c)) for c in project(point))
    return int(mask[max(v - radius_px, 0):v + radius_px, max(u - radius_px, 0):u + radius_px].sum())


HAND_DRAWN_PX = 300  # arm pixels around a hand's projection when the arm is drawn there (~3 000 seen)
FOLLOW_S = 30.0


def shown_at(browser: HeadlessChromium, path, state: RobotState) -> np.ndarray:
    """The arm mask of the first screenshot that shows both hands where ``state`` has them,
    within ``FOLLOW_S``: with software WebGL on a loaded machine the page can draw a pose a
    moment old (seen twice, once in CI: 197 and 254 pixels at a hand of a robot that had
    held still for a second, where ~3 000 is usual), so the test asserts that the page
    catches up, not that it already has."""
    deadline = time.monotonic() + FOLLOW_S
    while True:
        mask = drawn_arms(browser, path)
        near = [arm_pixels_near(mask, np.array(hand)) for hand in (state.hands.left, state.hands.right)]
        if min(near) > HAND_DRAWN_PX:
            return mask
        assert time.monotonic() < deadline, (
            f"after {FOLLOW_S} s the page still does not draw the hands at {state.hands} "
            f"(pixels {[project(np.array(h)) for h in (state.hands.left, state.hands.right)]}): "
            f"{near} arm pixels near them; last screenshot {path}")
        time.sleep(1.0)


STILL_M = 0.01  # a hand moving less than this moves a few pixels, well within arm_pixels_near's radius


def _hands_moved_m(a: RobotState, b: RobotState) -> float:
    return float(max(np.linalg.norm(np.subtract(a.hands.left, b.hands.left)),
                     np.linalg.norm(np.subtract(a.hands.right, b.hands.right))))


class LatestState:
    """The newest robot/state of the cell, from a subscriber in the test process.

    A ring channel of one, read from the test's own thread: no Python callback runs in
    this session. Twice in CI this test hung for an hour between two screenshots, while it
    published robot commands from the session whose callback subscriber took the states."""

    def __init__(self, session, cell: str) -> None:
        import zenoh

        self.state: RobotState | None = None
        self._sub = session.declare_subscriber(f"handover/{cell}/robot/state", zenoh.handlers.RingChannel(1))

    def close(self) -> None:
        self._sub.undeclare()

    def wait(self) -> RobotState:
        """The newest state received; waits at most 60 s for the first."""
        deadline = time.monotonic() + 60
        while True:
            sample = self._sub.try_recv()
            if sample is not None:
                self.state = decode(RobotState, sample.payload.to_bytes())
            elif self.state is not None:
                return self.state
            else:
                assert time.monotonic() < deadline, "no robot/state"
                time.sleep(0.05)

    def still(self, still_s: float = 1.0, timeout_s: float = 60.0) -> RobotState:
        """The newest state once the hands have held still (within ``STILL_M``) for
        ``still_s``: a screenshot, seconds long with software WebGL on a loaded machine,
        shows one pose only if the robot holds it."""
        deadline = time.monotonic() + timeout_s
        since, reference = time.monotonic(), self.wait()
        while True:
            time.sleep(0.1)
            state = self.wait()
            if _hands_moved_m(state, reference) > STILL_M:
                since, reference = time.monotonic(), state
            elif time.monotonic() - since >= still_s:
                return state
            assert time.monotonic() < deadline, f"the robot did not hold still for {still_s} s within {timeout_s} s"


def _assert_held(latest: LatestState, shown: RobotState) -> None:
    """The robot's hands did not move while the screenshot was taken."""
    moved_m = _hands_moved_m(latest.wait(), shown)
    assert moved_m <= 2 * STILL_M, f"the hands moved {moved_m:.3f} m during the screenshot"


@pytest.mark.skipif(find_browser() is None, reason="no Chromium installed (Debian package `chromium`)")
def test_viewer_page_shows_the_arms_where_they_are_and_follows_them(cell, tmp_path):
    from shared.bus import BusConfig, open_client_session

    port = free_port()
    # no handover starts: nothing resets the arms mid-test, and they hold no object that
    # would resist the commanded motion and keep them creeping after it
    cell.service("sim", "--await-trials")
    viewer = cell.service("viewer", "--port", str(port))
    wait_for_port(port, timeout_s=120)
    assert viewer.poll() is None
    session = open_client_session(BusConfig(connect=(cell.endpoint,), cell=cell.cell))
    latest = LatestState(session, cell.cell)
    try:
        with HeadlessChromium(tmp_path / "profile", width=WIDTH, height=HEIGHT) as browser:
            browser.call("Emulation.setDeviceMetricsOverride", width=WIDTH, height=HEIGHT,
                         deviceScaleFactor=1, mobile=False)
            browser.open(f"http://127.0.0.1:{port}")
            drawn_arms(browser, tmp_path / "loading.png")
            before = latest.still()
            first = shown_at(browser, tmp_path / "before.png", before)
            _assert_held(latest, before)

            # bend both elbows (j4) and turn both wrists (j6): the arms visibly move
            q = np.array(before.q)
            q[[3, 10]] += 0.6
            q[[5, 12]] -= 0.5
            command = session.declare_publisher(f"handover/{cell.cell}/robot/command")
            for _ in range(10):
                stamp = time.time()
                command.put(encode(RobotCommand(q=tuple(q), gripper=before.gripper, stamp=stamp, origin=stamp)))
                time.sleep(0.3)
            after = latest.still()
            second = shown_at(browser, tmp_path / "after.png", after)
            _assert_held(latest, after)
            # bad input on the bus: the viewer counts it and goes on
            session.put(f"handover/{cell.cell}/event/handover_start", encode(Event(
                kind="handover_start", detail={"index": 9, "depth_m": "deep"}, stamp=time.time(), origin=time.time())))
            time.sleep(1.0)
    finally:
        latest.close()  # no callback of ours runs while the session closes
        session.close()
    assert viewer.poll() is None, viewer.stderr.read()[-2000:]
    viewer.send_signal(signal.SIGTERM)
    assert viewer.wait(timeout=15) == 0

    moved_m = max(np.linalg.norm(np.subtract(after.hands.left, before.hands.left)),
                  np.linalg.norm(np.subtract(after.hands.right, before.hands.right)))
    assert moved_m > 0.05, moved_m  # the robot did move
    changed = np.logical_xor(first, second).sum() / max(first.sum(), 1)
    assert changed > 0.1, changed  # and the picture followed
