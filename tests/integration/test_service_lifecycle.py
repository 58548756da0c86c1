"""Services start as processes, announce themselves, and stop cleanly on SIGTERM."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import REPO, run_cli

pytestmark = pytest.mark.integration


def _alive(cell) -> list[str]:
    result = cell.cli("list", "--json", "--wait", "0.2")
    assert result.returncode == 0, result.stderr
    return sorted(json.loads(result.stdout)["services"])


def _wait_alive(cell, name: str, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if name in _alive(cell):
            return
        time.sleep(0.3)
    raise AssertionError(f"{name} never announced itself")


def test_sigterm_stops_a_service_within_two_seconds_and_its_token_goes(cell, tmp_path):
    service = cell.service("recorder", "--out", str(tmp_path / "r.mcap"))
    _wait_alive(cell, "recorder")
    sent = time.monotonic()
    service.send_signal(signal.SIGTERM)
    service.wait(timeout=5)
    elapsed_s = time.monotonic() - sent
    assert service.returncode == 0
    assert elapsed_s < 2.0, f"took {elapsed_s:.2f} s"
    assert "recorder" not in _alive(cell)


def test_sigint_stops_a_service_too(cell, tmp_path):
    service = cell.service("recorder", "--out", str(tmp_path / "r.mcap"))
    _wait_alive(cell, "recorder")
    service.send_signal(signal.SIGINT)
    assert service.wait(timeout=2.0) == 0


def test_services_wait_for_a_router_that_starts_later(tmp_path):
    from tests.conftest import free_port, wait_for_port

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    service = subprocess.Popen(
        [sys.executable, "-m", "services.recorder", "--connect", endpoint, "--out", str(tmp_path / "r.mcap")],
        cwd=REPO, stderr=subprocess.PIPE, text=True,
    )
    time.sleep(1.5)
    router = subprocess.Popen([sys.executable, "-m", "services.router", "--listen", endpoint], cwd=REPO)
    try:
        wait_for_port(port)
        time.sleep(2.0)
        assert service.poll() is None, service.stderr.read()
    finally:
        service.send_signal(signal.SIGTERM)
        service.wait(timeout=5)
        router.send_signal(signal.SIGTERM)
        router.wait(timeout=5)
    assert service.returncode == 0


def test_every_service_and_command_has_help():
    from services import SERVICE_NAMES

    top = run_cli("--help")
    assert top.returncode == 0 and "run" in top.stdout
    for name in SERVICE_NAMES:
        for command in (["run", name, "--help"],):
            result = run_cli(*command)
            assert result.returncode == 0, (name, result.stderr)
            assert "--connect" in result.stdout and "--cell" in result.stdout
        module = subprocess.run([sys.executable, "-m", f"services.{name}", "--help"], cwd=REPO,
                                capture_output=True, text=True, timeout=60)
        assert module.returncode == 0, (name, module.stderr)


def test_a_service_reconnects_when_the_router_restarts(tmp_path):
    from tests.conftest import free_port, wait_for_port

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"

    def start_router() -> subprocess.Popen:
        router = subprocess.Popen([sys.executable, "-m", "services.router", "--listen", endpoint], cwd=REPO)
        wait_for_port(port)
        return router

    router = start_router()
    recording = tmp_path / "r.mcap"
    service = subprocess.Popen(
        [sys.executable, "-m", "services.recorder", "--connect", endpoint, "--out", str(recording)], cwd=REPO
    )
    try:
        time.sleep(2.0)
        router.send_signal(signal.SIGTERM)
        router.wait(timeout=5)
        time.sleep(1.0)
        router = start_router()
        time.sleep(4.0)  # the client session finds the new router by itself
        published = run_cli("pub", "handover/cell0/mocap/receiver", '{"left": [1, 0, 1], "right": [1, 0.3, 1]}',
                            "--connect", endpoint)
        assert published.returncode == 0, published.stderr
        time.sleep(1.0)
    finally:
        service.send_signal(signal.SIGTERM)
        service.wait(timeout=5)
        router.send_signal(signal.SIGTERM)
        router.wait(timeout=5)
    info = json.loads(run_cli("info", str(recording), "--json").stdout)
    assert info["channels"]["handover/cell0/mocap/receiver"]["messages"] == 1
