"""Smoke test of `docker compose up`: the whole cell from the locally built image.

The cell is secured as compose runs it (credentials made for the test with
`handover secrets`): tools use the observer identity, an anonymous session and a
wrong identity get nothing through, and a service killed with SIGKILL is restarted
by compose's restart policy.

Runs when the image exists (built by `make image`) or when HANDOVER_COMPOSE_TEST=1
(then compose builds it, which needs `make image`'s base image and wheelhouse);
otherwise it skips. `.ci/run` builds the image first wherever a Docker engine runs.
HANDOVER_COMPOSE_TEST=0 always skips. The cell runs as its own compose project on a
free host port and writes its recording into a temporary folder, so it never collides
with a cell started by hand (`docker compose up`, port 7447).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import free_port, wait_until_listening

REPO = Path(__file__).resolve().parents[2]
IMAGE = os.environ.get("HANDOVER_IMAGE", "handover:latest")
CELL = "cell0"
SERVICES = {"sim", "mocap", "hsmm", "grip", "ik"}
STARTUP_TIMEOUT_S = 90.0
HANDOVER_TIMEOUT_S = 120

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def _compose_command() -> list[str] | None:
    """`docker compose` (v2 plugin) or `docker-compose` (v1), whichever works."""
    candidates = [["docker", "compose"], ["docker-compose"]]
    for command in candidates:
        if shutil.which(command[0]) is None:
            continue
        probe = subprocess.run([*command, "version"], capture_output=True, text=True)
        if probe.returncode == 0:
            return command
    return None


def _image_exists(image: str) -> bool:
    probe = subprocess.run(["docker", "image", "inspect", image], capture_output=True)
    return probe.returncode == 0


def _skip_reason() -> str | None:
    if shutil.which("docker") is None:
        return "docker is not installed"
    if subprocess.run(["docker", "info"], capture_output=True).returncode != 0:
        return "the Docker daemon is not reachable"
    if _compose_command() is None:
        return "neither `docker compose` nor `docker-compose` works"
    if os.environ.get("HANDOVER_COMPOSE_TEST") == "0":
        return "HANDOVER_COMPOSE_TEST=0"
    if os.environ.get("HANDOVER_COMPOSE_TEST") == "1":
        return None
    if not _image_exists(IMAGE):
        return f"image {IMAGE} does not exist: run `make image` first (or set HANDOVER_COMPOSE_TEST=1)"
    return None


def _cli(*args: str, timeout_s: float = 30.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "services.cli", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout_s)


def _alive(endpoint: str, *identity: str) -> set[str]:
    listing = _cli("list", "--json", "--wait", "0.5", "--connect", endpoint, "--cell", CELL, *identity)
    if listing.returncode != 0:
        return set()
    try:
        return set(json.loads(listing.stdout)["services"])
    except (json.JSONDecodeError, KeyError, TypeError):
        return set()


def test_compose_cell_hands_over(tmp_path: Path) -> None:
    reason = _skip_reason()
    if reason is not None:
        pytest.skip(reason)
    compose = _compose_command()
    assert compose is not None
    port = free_port()
    runs = tmp_path / "runs"
    runs.mkdir()
    secrets = tmp_path / "secrets"
    assert _cli("secrets", "--out", str(secrets)).returncode == 0
    observer = ("--credentials", str(secrets / "observer.cred"))
    env = {
        **os.environ,
        "HANDOVER_PORT": str(port),
        "HANDOVER_RUNS": str(runs),
        "HANDOVER_CELL": CELL,
        "HANDOVER_IMAGE": IMAGE,
        "HANDOVER_SECRETS": str(secrets),
        "COMPOSE_PROJECT_NAME": f"handover-test-{os.getpid()}",
    }
    endpoint = f"tcp/127.0.0.1:{port}"

    def run_compose(*args: str, timeout_s: float = 900.0) -> subprocess.CompletedProcess:
        return subprocess.run([*compose, *args], cwd=REPO, env=env, capture_output=True,
                              text=True, timeout=timeout_s)

    echo = None
    started = time.monotonic()
    try:
        up = run_compose("up", "-d")
        assert up.returncode == 0, f"compose up failed:\n{up.stdout}\n{up.stderr}"
        # The router is healthy once `up -d` returns (the services depend on it), so
        # the first handover's end can be awaited from here on.
        echo = subprocess.Popen(
            [sys.executable, "-m", "services.cli", "echo", f"handover/{CELL}/event/handover_end",
             "--count", "1", "--timeout", str(HANDOVER_TIMEOUT_S), "--connect", endpoint,
             "--cell", CELL, *observer],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )

        deadline = time.monotonic() + STARTUP_TIMEOUT_S
        alive: set[str] = set()
        while time.monotonic() < deadline and not SERVICES <= alive:
            alive = _alive(endpoint, *observer)
        all_alive_s = time.monotonic() - started
        assert SERVICES <= alive, f"alive after {STARTUP_TIMEOUT_S} s: {sorted(alive)}"

        out, err = echo.communicate(timeout=HANDOVER_TIMEOUT_S + 30)
        first_end_s = time.monotonic() - started
        lines = [line for line in out.splitlines() if line.strip()]
        assert echo.returncode == 0 and lines, f"no handover_end (rc {echo.returncode}):\n{err}"
        event = json.loads(lines[0])
        assert event["key"] == f"handover/{CELL}/event/handover_end"
        assert event["payload"]["kind"] == "handover_end"
        print(f"\ncompose: services alive after {all_alive_s:.1f} s, first handover_end "
              f"after {first_end_s:.1f} s ({event['payload']['detail'].get('outcome')})")
        _check_access(endpoint, secrets, observer)
        _check_restart(run_compose, endpoint, observer)
    except BaseException:
        logs = run_compose("logs", "--no-color", "--tail", "40", timeout_s=60)
        print(logs.stdout[-20000:], file=sys.stderr)
        raise
    finally:
        if echo is not None and echo.poll() is None:
            echo.kill()
            echo.communicate()
        down = run_compose("down", "--volumes", "--remove-orphans", timeout_s=180)
        assert down.returncode == 0, f"compose down failed:\n{down.stderr}"

    recording = runs / f"{CELL}.mcap"
    assert recording.is_file() and recording.stat().st_size > 0, "the recorder wrote nothing"
    info = _cli("info", str(recording), "--json")
    assert info.returncode == 0, info.stderr
    assert f"handover/{CELL}/event/handover_end" in info.stdout


def _check_access(endpoint: str, secrets: Path, observer: tuple[str, ...]) -> None:
    """Nobody but ik commands the robot: no login is refused, mocap's identity gets nothing through."""
    key = f"handover/{CELL}/robot/command"
    command = json.dumps({"seq": 424242, "q": [0.0] * 14, "gripper": [0.08, 0.08]})
    flags = ("--connect", endpoint, "--cell", CELL)
    echo = subprocess.Popen([sys.executable, "-m", "services.cli", "echo", key, "--timeout", "4", *flags, *observer],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_until_listening(echo)
    assert _cli("pub", key, command, *flags).returncode != 0, "an anonymous session was let in"
    for identity in ("mocap", "observer"):
        assert _cli("pub", key, command, *flags, "--credentials", str(secrets / f"{identity}.cred")).returncode == 0
    out, _ = echo.communicate(timeout=30)
    seqs = [json.loads(line)["payload"]["seq"] for line in out.splitlines() if line.strip()]
    assert seqs and 424242 not in seqs, "ik's commands arrive, nobody else's"


def _check_restart(run_compose, endpoint: str, observer: tuple[str, ...]) -> None:
    """SIGKILL of ik's container process: compose brings it back and commands flow again."""
    container = run_compose("ps", "-q", "ik").stdout.strip()
    pid = subprocess.run(["docker", "inspect", "-f", "{{.State.Pid}}", container],
                         capture_output=True, text=True, check=True).stdout.strip()
    subprocess.run(["kill", "-9", pid], check=True)
    deadline = time.monotonic() + STARTUP_TIMEOUT_S
    restarted = False
    while time.monotonic() < deadline and not restarted:
        time.sleep(1.0)
        state = subprocess.run(["docker", "inspect", "-f", "{{.RestartCount}} {{.State.Running}}", container],
                               capture_output=True, text=True).stdout.split()
        restarted = state[:2] == ["1", "true"] and "ik" in _alive(endpoint, *observer)
    assert restarted, "compose restarted the killed ik"
    commands = _cli("echo", f"handover/{CELL}/robot/command", "--count", "3", "--timeout", "60",
                    "--connect", endpoint, "--cell", CELL, *observer, timeout_s=90)
    assert commands.returncode == 0 and len(commands.stdout.splitlines()) == 3, commands.stderr
