"""Shared fixtures: a real Zenoh router on a free loopback port, service processes."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def wait_for_port(port: int, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with socket.socket() as probe:
            if probe.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise TimeoutError(f"nothing listens on 127.0.0.1:{port} after {timeout_s} s")


def wait_for(predicate, timeout_s: float, what: str) -> None:
    """Poll ``predicate`` until true; fail naming ``what`` after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.2)


def wait_until_listening(echo: subprocess.Popen, timeout_s: float = 60.0) -> subprocess.Popen:
    """Return a background ``handover echo`` (text pipes) once its stderr says it listens:
    a fixed head start missed the first messages on a loaded CI machine. The lines before
    that one are read by a thread (a pipe's buffered reader defeats select); the rest is
    left for ``communicate``."""
    said: list[str] = []
    listening = threading.Event()

    def read_until_listening() -> None:
        for line in echo.stderr:
            said.append(line)
            if line.startswith("handover echo: listening on"):
                break
        listening.set()

    threading.Thread(target=read_until_listening, daemon=True).start()
    if not listening.wait(timeout_s):
        raise AssertionError(f"handover echo did not listen within {timeout_s} s: {''.join(said)}")
    if not (said and said[-1].startswith("handover echo: listening on")):
        raise AssertionError(f"handover echo exited ({echo.wait()}) before it listened: {''.join(said)}")
    return echo


def run_cli(*args: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess:
    """Run ``handover ARGS`` (no bus flags added) to completion."""
    return subprocess.run([sys.executable, "-m", "services.cli", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout_s)


class Processes:
    """Service processes started by a test, all stopped with SIGTERM at teardown."""

    def __init__(self, endpoint: str, cell: str) -> None:
        self.endpoint = endpoint
        self.cell = cell
        self.started: list[subprocess.Popen] = []

    def service(self, name: str, *args: str) -> subprocess.Popen:
        """Start ``python -m services.<name>`` connected to the test's router."""
        command = [sys.executable, "-m", f"services.{name}", "--connect", self.endpoint,
                   "--cell", self.cell, *args]
        process = subprocess.Popen(
            command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        self.started.append(process)
        return process

    def cli(self, *args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
        """Run ``handover ARGS --connect <router> --cell <cell>`` to completion."""
        command = [sys.executable, "-m", "services.cli", *args, "--connect", self.endpoint,
                   "--cell", self.cell]
        return subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=timeout_s)

    def cli_background(self, *args: str) -> subprocess.Popen:
        command = [sys.executable, "-m", "services.cli", *args, "--connect", self.endpoint,
                   "--cell", self.cell]
        process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.started.append(process)
        return process

    def echo(self, keyexpr: str, *args: str) -> subprocess.Popen:
        """``handover echo KEYEXPR ARGS`` in the background, returned once it listens."""
        return wait_until_listening(self.cli_background("echo", keyexpr, *args))

    def stop_all(self) -> None:
        for process in self.started:
            if process.poll() is None:
                process.send_signal(signal.SIGTERM)
        for process in self.started:
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


@pytest.fixture
def router() -> Iterator[str]:
    """A real ``handover run router`` on a free loopback port; yields its endpoint."""
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    process = subprocess.Popen(
        [sys.executable, "-m", "services.router", "--listen", endpoint],
        cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
    )
    try:
        wait_for_port(port)
        yield endpoint
    finally:
        process.send_signal(signal.SIGTERM)
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()


@pytest.fixture
def cell(router: str, request: pytest.FixtureRequest) -> Iterator[Processes]:
    """A router plus a helper to start services and CLI tools against it."""
    processes = Processes(router, cell="test" + str(abs(hash(request.node.name)) % 10_000))
    try:
        yield processes
    finally:
        processes.stop_all()
