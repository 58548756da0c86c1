"""Drive a running cell through a participant's planned trials, recording each one.

The runner is one more participant on the bus (service name ``study``): for each
trial it starts an MCAP recording of the whole cell, publishes
``event/trial_request`` (shared/sim/trials.py) until the cell announces the trial's
``handover_start``, then waits for the matching ``handover_end``. It counts the
``plan/hands`` of each controller that answer the trial's frames, which shows whether the
planned controller, and only it, steered the robot.
"""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from shared.bus import Node
from shared.contract import HandoverEnd, HandoverStart, HandsPlan, TrialRequest, TrialRequestDetail
from shared.episode import EpisodeGate
from shared.recording import LoggedSample, McapLog
from shared.study.plan import Trial
from shared.study.trial_log import TrialRecord, merge_records, read_trial_records, write_trial_log

LOG = logging.getLogger("handover.study")
SERVICE = "study"


@dataclass(frozen=True)
class RunConfig:
    """``start_timeout_s``: how long a request may go unanswered; ``end_timeout_s``: how
    long after its start a trial may take (keep it above ``episode.timeout_s``);
    ``resend_s``: the request is repeated this often until the start is seen;
    ``end_record_wait_s``: how long the recording may lag the runner in seeing the end."""

    start_timeout_s: float = 30.0
    end_timeout_s: float = 60.0
    resend_s: float = 1.0
    end_record_wait_s: float = 2.0


def trial_id(trial: Trial) -> str:
    return f"{trial.participant}-{trial.trial}"


class StudyRunner:
    """Runs trials over an open ``study`` node; one recording per trial in ``out``."""

    def __init__(self, node: Node, out: Path, config: RunConfig = RunConfig()) -> None:
        self.node, self.out, self.config = node, Path(out), config
        node.subscribe(HandoverStart)
        node.subscribe(HandoverEnd)
        node.subscribe(HandsPlan)
        self._request = node.publisher(TrialRequest)
        self._gate = EpisodeGate()

    def run(self, trials: Sequence[Trial], on_trial: Callable[[TrialRecord], None] = lambda r: None,
            ) -> list[TrialRecord]:
        """Every trial in order; after each one the participant's log is rewritten with it
        merged into what earlier runs logged there."""
        records: list[TrialRecord] = []
        for trial in trials:
            folder = self.out / trial.participant
            earlier = read_trial_records(folder)
            record = self.run_trial(trial)
            records.append(record)
            write_trial_log(merge_records(earlier, [record]), folder)
            on_trial(record)
        return records

    def run_trial(self, trial: Trial) -> TrialRecord:
        ident = trial_id(trial)
        path = self.out / trial.participant / f"trial_{trial.trial:02d}.mcap"
        log = McapLog(path)
        ends_recorded = threading.Event()

        def record(sample) -> None:
            key = str(sample.key_expr)
            log.write(LoggedSample(key, time.time_ns(), sample.payload.to_bytes()))
            if key.endswith("/event/handover_end"):
                ends_recorded.set()

        recorder = self.node.session.declare_subscriber(f"handover/{self.node.config.cell}/**", record)
        try:
            started, ended, plans, requested_s = self._drive(trial, ident)
            # the runner's own subscriber may see the end before the recording's callback does
            if ended is not None:
                ends_recorded.wait(timeout=self.config.end_record_wait_s)
        finally:
            recorder.undeclare()
            log.close()
        outcome = ended.detail.outcome if ended is not None else ("no_end" if started is not None else "no_start")
        LOG.info("trial %s (%s, %s): %s", ident, trial.condition, trial.object, outcome)
        return TrialRecord(
            participant=trial.participant, trial=trial.trial, block=trial.block, condition=trial.condition,
            object=trial.object, trial_id=ident,
            handover_index=None if started is None else started.detail.index,
            outcome=outcome,
            duration_s=None if ended is None else ended.detail.duration_s,
            requested_at_s=requested_s,
            started_at_s=None if started is None else started.stamp,
            ended_at_s=None if ended is None else ended.stamp,
            start_wait_s=None if started is None else round(started.stamp - requested_s, 4),
            plans_hsmm=plans["hsmm"], plans_baseline=plans["baseline"],
            recording=str(path), recorded_messages=log.count,
        )

    def _drive(self, trial: Trial, ident: str) -> tuple[HandoverStart | None, HandoverEnd | None, Counter, float]:
        request = TrialRequest(detail=TrialRequestDetail(trial=ident, object=trial.object, controller=trial.condition))
        requested_s = self._request.put(request).stamp
        started: HandoverStart | None = None
        plans: Counter = Counter()
        resend_at = time.monotonic() + self.config.resend_s
        deadline = time.monotonic() + self.config.start_timeout_s
        while not self.node.stop.is_set():
            now = time.monotonic()
            if now > deadline:
                return started, None, plans, requested_s
            if started is None and now > resend_at:
                self._request.put(request)
                resend_at = now + self.config.resend_s
            received = self.node.receive(min(0.2, max(deadline - now, 0.0)))
            if received is None:
                continue
            for message in self._gate.screen([received.message], self.node.counters):
                match message:
                    case HandoverStart(detail=detail) if detail.trial == ident:
                        started = message
                        deadline = time.monotonic() + self.config.end_timeout_s
                    case HandoverEnd(detail=detail) if started is not None and detail.index == started.detail.index:
                        return started, message, plans, requested_s
                    case HandsPlan(controller=controller) if started is not None:
                        plans[controller or "unnamed"] += 1
        return started, None, plans, requested_s
