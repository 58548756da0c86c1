"""Process-level plumbing shared by every service: logging and stop signals."""

from __future__ import annotations

import logging
import signal
import sys
import threading


def configure_logging(level: str = "INFO") -> None:
    """Logs go to stderr, so stdout stays free for ``--json`` output and echo lines."""
    logging.basicConfig(
        stream=sys.stderr,
        level=getattr(logging, level.upper(), logging.INFO),
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )


def stop_on_signals(stop: threading.Event) -> None:
    """SIGINT and SIGTERM set ``stop``; the service loop notices and closes cleanly."""

    def handler(signum: int, _frame: object) -> None:
        logging.getLogger(__name__).info("received %s, stopping", signal.Signals(signum).name)
        stop.set()

    signal.signal(signal.SIGINT, handler)
    signal.signal(signal.SIGTERM, handler)
