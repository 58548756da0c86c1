"""``handover replay --sources-only --check``: a recording's sources into live services, outputs compared.

Only what no checked stage computes is replayed: ``mocap/receiver``,
``robot/state`` and ``event/handover_start``, re-keyed to the live cell. The
recorded ``robot/state`` is replayed whether the robot was real or simulated: a
stage's outputs can only be compared with the recorded ones when its inputs are
the recorded ones, and a live simulator would make them differ by its timing, not
by the pipeline. What this tests is the bus path the offline check leaves out:
validation, the inbox, the episode gate, the services' own processes.

Two verdicts, both required:

- **exact**: the live session (sources as sent, outputs as received, the live
  services' own configurations) is written as a recording and checked offline:
  every live output must rebuild bit for bit from the inputs it names. Whatever the
  timing, this fails only if the bus path or a service computed something else.
- **within tolerance**: live outputs are matched with recorded ones by ``origin``
  (the mocap frame they descend from, re-stamped on the way out and mapped back
  here) and compared (numbers only; ``FLAG_FIELDS`` are counted). Zenoh orders per
  key only, so a live stage may pair a frame with a state one cycle apart from the
  recording's, or restart a handover from the next state; the difference is then
  the robot's motion in that time, which is what the tolerance (on each stage's p99)
  is for. How often a stage used the same state as recorded is reported.
"""

from __future__ import annotations

import tempfile
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zenoh

from shared.bus import KeyPublishers
from shared.contract import Event, ReceiverHands, RobotState, decode_for_key
from shared.contract.keys import ROOT
from shared.errors import ContractError
from shared.recording.check import CheckReport, check_recording
from shared.recording.compare import IGNORED_FIELDS, DiffStats, field_differences
from shared.recording.mcap_log import LoggedSample, McapLog
from shared.recording.provenance import SERVICE_METADATA_PREFIX, config_key
from shared.recording.reading import load_recording
from shared.recording.replay import replay
from shared.recording.stages import STAGES

SOURCE_TOPICS = (ReceiverHands.TOPIC, RobotState.TOPIC, "event/handover_start")
FLAG_FIELDS = ("reached", "limited", "status")
"""Diagnostics that flip on sub-millimetre differences (IK reach tolerance, a limit just touched,
closed form or QP): counted when they differ, not compared as numbers."""
LIVE_IGNORED = (*IGNORED_FIELDS, "origin", "inputs", *FLAG_FIELDS)
"""Live outputs have their own seq and stamps, re-stamped origins and their publishers' input seqs."""
DEFAULT_LIVE_TOLERANCE = 0.05
MAX_MISSING_FRACTION = 0.05
SETTLE_S = 1.5
"""After the last source, how long the live pipeline gets to answer."""


def _topic(key: str) -> str:
    return "/".join(key.split("/")[2:])


@dataclass
class LiveStage:
    """One stage's live outputs against the recorded ones."""

    topic: str
    stats: DiffStats
    recorded: int = 0
    live: int = 0
    unmatched: int = 0
    same_state: int = 0
    flags_differ: int = 0

    @property
    def missing(self) -> int:
        return self.recorded - self.stats.compared

    def ok(self) -> bool:
        return (self.stats.compared > 0 and self.stats.p99 <= self.stats.tolerance
                and self.missing <= MAX_MISSING_FRACTION * self.recorded)

    def as_dict(self) -> dict[str, Any]:
        return {"key_topic": self.topic, "recorded": self.recorded, "live": self.live, "missing": self.missing,
                "unmatched_live": self.unmatched, "same_state_as_recorded": self.same_state,
                "flags_differ": self.flags_differ, "ok": self.ok(),
                **self.stats.as_dict()}


@dataclass
class LiveReport:
    """The live check: per stage, and whether every stage was within tolerance."""

    path: str
    tolerance: float
    sent: int = 0
    stages: dict[str, LiveStage] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)
    exact: CheckReport | None = None
    """The offline check of the live session: live outputs against their own named inputs."""

    @property
    def within_tolerance(self) -> bool:
        return bool(self.stages) and all(stage.ok() for stage in self.stages.values())

    @property
    def ok(self) -> bool:
        return self.within_tolerance and self.exact is not None and self.exact.ok

    def as_dict(self) -> dict[str, Any]:
        return {"path": self.path, "tolerance": self.tolerance, "sent": self.sent, "ok": self.ok,
                "within_tolerance": self.within_tolerance,
                "stages": {topic: stage.as_dict() for topic, stage in self.stages.items()},
                "exact": None if self.exact is None else self.exact.as_dict(), "problems": list(self.problems)}


class _Collector:
    """Live outputs of the checked stages, decoded, by topic (Zenoh callbacks: locked), and
    written to the live session's recording as they arrive."""

    def __init__(self, session: zenoh.Session, cell: str, log: McapLog) -> None:
        self._log = log
        self._lock = threading.Lock()
        self.outputs: dict[str, list] = {spec.topic: [] for spec in STAGES}
        self.invalid: Counter = Counter()
        self._subscribers = [session.declare_subscriber(f"{ROOT}/{cell}/{spec.topic}", self._on_sample)
                             for spec in STAGES]

    def _on_sample(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        data = sample.payload.to_bytes()
        self._log.write(LoggedSample(key, time.time_ns(), data))
        try:
            message = decode_for_key(key, data)
        except ContractError:
            self.invalid[key] += 1
            return
        with self._lock:
            self.outputs[_topic(key)].append(message)

    def close(self) -> None:
        for subscriber in self._subscribers:
            subscriber.undeclare()


def pipeline_services(path: Path) -> list[str]:
    """The services a live check of ``path`` needs: the recorded controller, grip and ik."""
    controllers = set()
    for sample in load_recording(path).samples:
        if _topic(sample.key) == STAGES[0].topic:
            try:
                controllers.add(STAGES[0].service_of(decode_for_key(sample.key, sample.data)))
            except ContractError:
                continue
    return sorted(controllers or {"hsmm"}) + ["grip", "ik"]


def _write_live_configurations(session: zenoh.Session, cell: str, services: list[str], log: McapLog,
                                problems: list[str]) -> None:
    """The live services' own provenance, so the live session rebuilds with what they run."""
    for service in services:
        replies = [reply.ok for reply in session.get(config_key(cell, service), timeout=2.0) if reply.ok is not None]
        if replies:
            log.write_metadata(SERVICE_METADATA_PREFIX + service, {"json": replies[0].payload.to_bytes().decode()})
        else:
            problems.append(f"the live {service} did not say what it runs with")


def live_check(path: Path, session: zenoh.Session, cell: str, *, tolerance: float = DEFAULT_LIVE_TOLERANCE,
               speed: float = 1.0, should_stop: Callable[[], bool] = lambda: False,
               live_out: Path | None = None, wait_subscribers_s: float = 3.0) -> LiveReport:
    """Replay the sources of ``path`` into ``cell`` and compare the live outputs (see the module doc).

    The live session is written to ``live_out`` (default: a temporary file, removed after)."""
    with tempfile.TemporaryDirectory() as scratch:
        live_path = live_out or Path(scratch) / "live.mcap"
        report = _live_check(path, session, cell, tolerance, speed, should_stop, live_path, wait_subscribers_s)
        report.exact = check_recording(live_path)
    return report


def _live_check(path: Path, session: zenoh.Session, cell: str, tolerance: float, speed: float,
                should_stop: Callable[[], bool], live_path: Path, wait_subscribers_s: float) -> LiveReport:
    recording = load_recording(path)
    report = LiveReport(str(path), tolerance)
    if recording.truncated:
        report.problems.append(recording.truncated)
    sources = [LoggedSample(f"{ROOT}/{cell}/{_topic(s.key)}", s.log_time_ns, s.data)
               for s in recording.samples if _topic(s.key) in SOURCE_TOPICS]
    recorded: dict[str, dict[float, Any]] = {spec.topic: {} for spec in STAGES}
    for sample in recording.samples:
        if _topic(sample.key) in recorded:
            try:
                message = decode_for_key(sample.key, sample.data)
            except ContractError:
                continue
            recorded[_topic(sample.key)].setdefault(message.origin, message)
    origins: dict[float, float] = {}

    log = McapLog(live_path)
    _write_live_configurations(session, cell, pipeline_services(path), log, report.problems)

    def remember(sample: LoggedSample, payload: bytes) -> None:
        """Live origin -> recorded origin, for every replayed source frame; the sent payload recorded."""
        log.write(LoggedSample(sample.key, time.time_ns(), payload))
        try:
            before, after = decode_for_key(sample.key, sample.data), decode_for_key(sample.key, payload)
        except ContractError:
            return
        if not isinstance(before, Event):
            origins[after.origin] = before.origin

    collector = _Collector(session, cell, log)
    publishers = KeyPublishers(session, (sample.key for sample in sources))
    try:
        # Once the services' subscriptions have reached this session, the router has also
        # taken the collector's, declared earlier on the same link: nothing is sent too early.
        if not publishers.await_subscribers(wait_subscribers_s):
            report.problems.append(f"no service subscribed to the sources within {wait_subscribers_s:g} s")
        report.sent = replay(sources, publishers.put, speed=speed, should_stop=should_stop, sent_hook=remember,
                             keep_spacing=True)
        time.sleep(SETTLE_S)
    finally:
        collector.close()
        log.close()
    for key, count in collector.invalid.items():
        report.problems.append(f"{key}: {count} invalid live payloads")
    for spec in STAGES:
        stage = report.stages[spec.topic] = LiveStage(spec.topic, DiffStats(tolerance, LIVE_IGNORED),
                                                      recorded=len(recorded[spec.topic]))
        for message in collector.outputs[spec.topic]:
            stage.live += 1
            match = recorded[spec.topic].get(origins.get(message.origin, -1.0))
            if match is None:
                stage.unmatched += 1
                continue
            stage.stats.add(match, message, 0)
            flags = field_differences(match, message, ())
            stage.flags_differ += any(flags.get(name, 0.0) > 0 for name in FLAG_FIELDS)
            if (match.inputs or {}).get(RobotState.TOPIC) == (message.inputs or {}).get(RobotState.TOPIC):
                stage.same_state += 1
    return report
