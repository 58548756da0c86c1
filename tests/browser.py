"""Headless Chromium driven over the DevTools protocol, for tests of the web viewer.

Only Debian's ``chromium`` package and the ``websockets`` client (a viser
dependency) are used: no browser download, no test-only driver. WebGL runs on
SwiftShader, Chromium's software renderer.
"""

from __future__ import annotations

import base64
import itertools
import json
import shutil
import subprocess
import time
from pathlib import Path

CANDIDATES = ("chromium", "chromium-browser", "google-chrome")


def find_browser() -> str | None:
    return next((path for name in CANDIDATES if (path := shutil.which(name))), None)


class HeadlessChromium:
    """One headless browser with one page; ``with HeadlessChromium(profile_dir) as browser:``."""

    def __init__(self, profile: Path, *, width: int = 1024, height: int = 768) -> None:
        executable = find_browser()
        if executable is None:
            raise RuntimeError(f"no browser found (looked for {', '.join(CANDIDATES)})")
        self.size = (width, height)
        self._process = subprocess.Popen(
            [executable, "--headless=new", "--no-sandbox", "--no-first-run", "--mute-audio",
             "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--hide-scrollbars",
             f"--window-size={width},{height}", f"--user-data-dir={profile}", "--remote-debugging-port=0",
             "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        port_file = Path(profile) / "DevToolsActivePort"
        deadline = time.monotonic() + 60
        while not (port_file.exists() and len(port_file.read_text().splitlines()) >= 2):
            if time.monotonic() > deadline or self._process.poll() is not None:
                self.close()
                raise RuntimeError("chromium did not open its DevTools port")
            time.sleep(0.1)
        self._port = int(port_file.read_text().splitlines()[0])
        self._ids = itertools.count(1)
        self._socket = None

    def __enter__(self) -> HeadlessChromium:
        from urllib.request import urlopen
        from websockets.sync.client import connect

        with urlopen(f"http://127.0.0.1:{self._port}/json/list", timeout=10) as reply:
            page = next(t for t in json.load(reply) if t["type"] == "page")
        self._socket = connect(page["webSocketDebuggerUrl"], max_size=None, open_timeout=20)
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def call(self, method: str, timeout_s: float = 60.0, **params) -> dict:
        """One DevTools command; waits at most ``timeout_s`` for its reply (events in between
        are skipped, and do not extend the wait: a page that keeps sending them while its
        software-rendered frame never comes hung a CI run for ten minutes), else TimeoutError."""
        ident = next(self._ids)
        self._socket.send(json.dumps({"id": ident, "method": method, "params": params}))
        deadline = time.monotonic() + timeout_s
        while (remaining_s := deadline - time.monotonic()) > 0:
            reply = json.loads(self._socket.recv(timeout=remaining_s))
            if reply.get("id") == ident:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
        raise TimeoutError(f"{method}: no reply within {timeout_s} s")

    def open(self, url: str, timeout_s: float = 60.0) -> None:
        """Navigate and wait for the page's load event."""
        self.call("Page.enable")
        self.call("Page.navigate", url=url)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if json.loads(self._socket.recv(timeout=timeout_s)).get("method") == "Page.loadEventFired":
                return
        raise RuntimeError(f"{url} did not load within {timeout_s} s")

    def screenshot(self, path: Path, timeout_s: float = 60.0) -> Path:
        data = self.call("Page.captureScreenshot", timeout_s=timeout_s, format="png")["data"]
        Path(path).write_bytes(base64.b64decode(data))
        return Path(path)

    def close(self) -> None:
        if self._socket is not None:
            self._socket.close()
            self._socket = None
        if self._process.poll() is None:
            self._process.terminate()
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
