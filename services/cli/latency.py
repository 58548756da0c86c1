"""What ``handover list`` adds about latency: robot commands seen while it waits, per stage."""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING

from shared.contract import RobotCommand, decode, topic_key
from shared.errors import ContractError

if TYPE_CHECKING:
    import zenoh


class TracedCommands:
    """Keeps every valid ``robot/command`` of a cell until closed (a listing lasts seconds)."""

    def __init__(self, session: zenoh.Session, cell: str) -> None:
        self.messages: list[RobotCommand] = []
        self._lock = threading.Lock()
        self._subscriber = session.declare_subscriber(topic_key(cell, RobotCommand), self._on_sample)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            message = decode(RobotCommand, sample.payload.to_bytes())
        except ContractError:
            return  # an observer: what it cannot read, it skips
        with self._lock:
            self.messages.append(message)

    def close(self) -> None:
        self._subscriber.undeclare()


def print_stage_table(stages: dict[str, dict[str, object]]) -> None:
    """p50/p99 [ms] per stage of the pipeline that produced the commands."""
    if not stages:
        print("no traced robot/command seen")
        return
    print("stage".ljust(12) + "in p50/p99 ms".rjust(20) + "stage p50/p99 ms".rjust(20)
          + "since frame p50/p99".rjust(22) + "count".rjust(8))
    for name, row in stages.items():
        cells = [f"{row[k]['p50']:.2f} / {row[k]['p99']:.2f}" for k in ("in_ms", "stage_ms", "since_origin_ms")]  # type: ignore[index]
        print(name.ljust(12) + cells[0].rjust(20) + cells[1].rjust(20) + cells[2].rjust(22) + str(row["count"]).rjust(8))
