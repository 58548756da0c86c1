"""A whole cell on this machine: the router and every service as separate processes.

Processes, not forks (Zenoh sessions do not survive ``fork()``). Each
service's log goes to a file of its own in the run folder, so a failure can be
read afterwards, and a service that dies early is reported with the end of its
log instead of a silent hang.
"""

from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from shared.config import REPO_ROOT
from shared.contract.keys import ALIVE, ROOT
from shared.errors import HandoverError


class CellError(HandoverError):
    """A service of the local cell failed to start or died."""


def wait_for_services(session, cell: str, names: list[str], timeout_s: float = 90.0,
                      while_waiting: Callable[[], None] = lambda: None) -> None:
    """Block until each named service of ``cell`` has its liveliness token on the bus
    (a service declares it once it is ready); ``while_waiting`` may raise to give up early."""
    deadline = time.monotonic() + timeout_s
    missing = set(names)
    while missing:
        while_waiting()
        replies = session.liveliness().get(f"{ROOT}/{cell}/{ALIVE}/*", timeout=1.0)
        missing -= {str(reply.ok.key_expr).rsplit("/", 1)[-1] for reply in replies if reply.ok is not None}
        if missing and time.monotonic() > deadline:
            raise CellError(f"{', '.join(sorted(missing))} did not come up within {timeout_s:.0f} s")
        if missing:
            time.sleep(0.2)


def free_tcp_endpoint() -> str:
    """A loopback endpoint nobody listens on, so a demo never collides with a running cell."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{probe.getsockname()[1]}"


@dataclass
class LocalCell:
    """Starts services with ``python -m services.<name>`` against one router.

    With ``secrets_dir`` (from ``handover secrets``) the cell is secured the way compose
    runs it: the router logs sessions in from its ``users.txt`` and each service uses
    the identity of its own name (as a client of the router: ``shared.bus.session``).
    """

    log_dir: Path
    cell: str = "demo"
    endpoint: str = field(default_factory=free_tcp_endpoint)
    extra_args: tuple[str, ...] = ()
    processes: dict[str, subprocess.Popen] = field(default_factory=dict)
    secrets_dir: Path | None = None

    def start_router(self, mesh: tuple[str, ...] = ()) -> None:
        """The cell's router on ``endpoint``; ``mesh``: other routers to link with (one per host)."""
        users = [] if self.secrets_dir is None else ["--users", str(self.secrets_dir / "users.txt")]
        self._spawn("router", ["--listen", self.endpoint, *users, *(a for e in mesh for a in ("--mesh", e))])
        host, port = self.endpoint.split("/", 1)[1].rsplit(":", 1)
        deadline = time.monotonic() + 15.0
        while time.monotonic() < deadline:
            self.check_alive()
            with socket.socket() as probe:
                if probe.connect_ex((host, int(port))) == 0:
                    return
            time.sleep(0.05)
        raise CellError(f"the router did not listen on {self.endpoint} within 15 s")

    def start(self, name: str, *args: str) -> None:
        identity = [] if self.secrets_dir is None else ["--credentials", str(self.secrets_dir / f"{name}.cred")]
        self._spawn(name, ["--connect", self.endpoint, "--cell", self.cell, *identity, *self.extra_args, *args])

    def _spawn(self, name: str, args: list[str]) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log = (self.log_dir / f"{name}.log").open("w")
        self.processes[name] = subprocess.Popen(
            [sys.executable, "-m", f"services.{name}", *args],
            cwd=REPO_ROOT, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
        )

    def wait_until_alive(self, session, names: list[str], timeout_s: float = 90.0) -> None:
        """Block until each named service's liveliness token is on the bus."""
        wait_for_services(session, self.cell, names, timeout_s, while_waiting=self.check_alive)

    def check_alive(self) -> None:
        """Raise with the end of its log if any service has exited."""
        for name, process in self.processes.items():
            if process.poll() is not None:
                tail = (self.log_dir / f"{name}.log").read_text(errors="replace").splitlines()[-15:]
                raise CellError(
                    f"service {name} exited with code {process.returncode}; its log ends:\n  "
                    + "\n  ".join(tail)
                )

    def stop(self, timeout_s: float = 5.0) -> dict[str, int]:
        """SIGTERM everyone (services first, router last); returns exit codes."""
        order = [n for n in self.processes if n != "router"] + (["router"] if "router" in self.processes else [])
        for name in order:
            if self.processes[name].poll() is None:
                self.processes[name].send_signal(signal.SIGTERM)
        codes = {}
        for name in order:
            process = self.processes[name]
            try:
                codes[name] = process.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                process.kill()
                codes[name] = process.wait()
        return codes
