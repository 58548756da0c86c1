"""``handover check``: a recording is a regression test of the planning, grip and ik stages.

Offline, without a bus: each stage is rebuilt from the configuration its service
announced (recording metadata ``config/<service>``, see ``provenance``) and fed,
output by output, the recorded messages that output names in ``inputs``, in the
order the service consumed them. Each stage is fed its own recorded inputs, not
what the stage before it recomputes, so a change shows up in the stage it was made
in, and the report names the first stage to diverge. With the recording's code and
configuration every output is rebuilt bit for bit.

A stage can only be rebuilt where its state is known: from a service's first
output (``seq`` 0) or from a handover start on. Outputs before that (a recording
begun while the cell ran), after a gap in a service's outputs, or naming inputs the
recording does not hold are counted as skipped, with the reason.
"""

from __future__ import annotations

import copy
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgpack

from shared.config import parse_override, set_dotted
from shared.contract import SCHEMA_VERSION, Message, decode_for_key
from shared.contract.codec import unpack_map
from shared.errors import ContractError, HandoverError
from shared.recording.compare import DiffStats
from shared.recording.provenance import (
    RECORDING_METADATA,
    SERVICE_METADATA_PREFIX,
    Provenance,
    resolve_file,
    sha256_of,
)
from shared.recording.reading import load_recording
from shared.recording.stages import STAGES, StageSpec, feed_order, input_topic
from shared.stages import EVENT_INPUT, Stage
from shared.stages.registry import build_stage

DEFAULT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Entry:
    """One valid recorded message: where it is in the file, its cell and topic."""

    index: int
    cell: str
    topic: str
    log_time_ns: int
    message: Message


@dataclass
class StageReport:
    """What the check found for one service's outputs in one cell."""

    cell: str
    service: str
    topic: str
    stats: DiffStats
    outputs: int = 0
    skipped: Counter = field(default_factory=Counter)
    gaps: int = 0
    """Places where the service's ``seq`` jumps: its outputs the recording lost."""
    first_index: int | None = None
    """File position of the first divergence (orders the stages by when they diverged)."""

    def as_dict(self) -> dict[str, Any]:
        return {"cell": self.cell, "service": self.service, "key": f"handover/{self.cell}/{self.topic}",
                "outputs": self.outputs, "gaps": self.gaps, "checked": self.stats.compared, "skipped": dict(self.skipped),
                **self.stats.as_dict()}


@dataclass
class CheckReport:
    """The whole check: one report per stage, problems with the recording, the verdict."""

    path: str
    tolerance: float
    stages: list[StageReport] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def checked(self) -> int:
        return sum(stage.stats.compared for stage in self.stages)

    @property
    def first_diverging(self) -> StageReport | None:
        diverged = [stage for stage in self.stages if stage.first_index is not None]
        return min(diverged, key=lambda stage: stage.first_index) if diverged else None  # type: ignore[arg-type, return-value]

    @property
    def ok(self) -> bool:
        return self.checked > 0 and self.first_diverging is None

    def as_dict(self) -> dict[str, Any]:
        first = self.first_diverging
        return {"path": self.path, "tolerance": self.tolerance, "ok": self.ok, "checked": self.checked,
                "first_diverging_stage": None if first is None else {
                    "service": first.service, "key": f"handover/{first.cell}/{first.topic}",
                    **first.stats.first.as_dict()},  # type: ignore[union-attr]
                "stages": [stage.as_dict() for stage in self.stages], "problems": list(self.problems)}


def _topic_of(key: str) -> tuple[str, str]:
    parts = key.split("/")
    return (parts[1], "/".join(parts[2:])) if len(parts) > 2 else ("", key)


def _decode_all(samples: Sequence, problems: list[str]) -> list[Entry]:
    """Valid messages; invalid payloads and other contract versions are counted per key."""
    entries: list[Entry] = []
    invalid: dict[str, list] = defaultdict(lambda: [0, ""])
    versions: Counter = Counter()
    for index, sample in enumerate(samples):
        cell, topic = _topic_of(sample.key)
        try:
            entries.append(Entry(index, cell, topic, sample.log_time_ns, decode_for_key(sample.key, sample.data)))
        except ContractError as error:
            version = _version_of(sample.data)
            if version is not None:
                versions[version] += 1
            else:
                record = invalid[sample.key]
                record[0] += 1
                record[1] = record[1] or str(error)
    for version, count in sorted(versions.items(), key=str):
        problems.append(f"{count} messages of contract v{version}: this build speaks v{SCHEMA_VERSION}; "
                        "they were not checked (check with the build that recorded them)")
    for key, (count, first_error) in sorted(invalid.items()):
        problems.append(f"{key}: {count} invalid payloads, skipped (first: {first_error})")
    return entries


def _version_of(data: bytes) -> object | None:
    """The ``v`` of a msgpack map of another contract version, else None."""
    try:
        unpack_map(data)
    except ContractError as error:
        if "unsupported schema version" not in str(error):
            return None
        return msgpack.unpackb(data, raw=False).get("v")
    return None


class _Trees:
    """Each service's configuration from the recording's metadata, with ``--set`` on top."""

    def __init__(self, metadata: dict[str, dict[str, str]], overrides: Sequence[str], problems: list[str]) -> None:
        self._problems = problems
        self._overrides = [parse_override(override) for override in overrides]
        self._by_service: dict[str, Provenance] = {}
        self._fallback: Provenance | None = None
        for name, record in metadata.items():
            try:
                provenance = Provenance.from_json(record.get("json", ""))
            except ValueError as error:
                problems.append(f"metadata {name!r} is not a readable configuration ({error}); ignored")
                continue
            if name == RECORDING_METADATA:
                self._fallback = provenance
            elif name.startswith(SERVICE_METADATA_PREFIX):
                service, _, again = name[len(SERVICE_METADATA_PREFIX):].partition("#")
                if again:
                    problems.append(f"{service} ran with a second configuration during the recording; "
                                    "its outputs are rebuilt with the first")
                self._by_service.setdefault(service, provenance)
        self._warned: set[str] = set()
        self._warned_files: set[tuple[str, str]] = set()

    def tree(self, service: str) -> dict[str, Any] | None:
        provenance = self._by_service.get(service)
        if provenance is None:
            provenance = self._fallback
            if service not in self._warned:
                self._warned.add(service)
                self._problems.append(
                    f"the recording does not say what {service} ran with"
                    + ("; rebuilt with the recorder's configuration" if provenance else "; its outputs are skipped"))
        if provenance is None:
            return None
        self._check_files(service, provenance)
        tree = copy.deepcopy(provenance.tree)
        for key, value in self._overrides:
            set_dotted(tree, key, value)
        return tree

    def _check_files(self, service: str, provenance: Provenance) -> None:
        for key, recorded in provenance.files.items():
            now = sha256_of(resolve_file(str(recorded.get("path"))))
            if now != recorded.get("sha256") and (service, key) not in self._warned_files:
                self._warned_files.add((service, key))
                self._problems.append(f"{service}: {key} = {recorded.get('path')} has changed since the recording "
                                      f"(sha256 {str(recorded.get('sha256'))[:12]} then, {str(now)[:12]} now)")


class _Inputs:
    """Recorded messages by (cell, topic, seq), to resolve an output's ``inputs``."""

    def __init__(self, entries: list[Entry]) -> None:
        self._by_seq: dict[tuple[str, str, int], list[Entry]] = defaultdict(list)
        for entry in entries:
            self._by_seq[(entry.cell, entry.topic, entry.message.seq)].append(entry)

    def find(self, cell: str, key: str, seq: int, before_index: int) -> Message | None:
        """The message a service used: the newest one with that seq recorded before the output
        (a restarted publisher counts again from 0), else the first one after it."""
        candidates = self._by_seq.get((cell, input_topic(key), seq), [])
        earlier = [entry for entry in candidates if entry.index < before_index]
        chosen = earlier[-1] if earlier else (candidates[0] if candidates else None)
        return None if chosen is None else chosen.message


class _StageRun:
    """Feeds one service's recorded outputs' inputs to its rebuilt stage and compares."""

    def __init__(self, spec: StageSpec, report: StageReport, tree: dict[str, Any] | None, inputs: _Inputs) -> None:
        self.spec, self.report, self.tree, self.inputs = spec, report, tree, inputs
        self.stage: Stage | None = None
        self.synced = False
        self.last_seq: int | None = None
        self.last_event: int | None = None

    def _fresh(self) -> Stage:
        try:
            return build_stage(self.report.service, self.tree)  # type: ignore[arg-type]
        except HandoverError as error:
            raise HandoverError(f"cannot rebuild {self.report.service} from the recorded configuration: {error}") from None

    def check(self, entry: Entry) -> None:
        self.report.outputs += 1
        message = entry.message
        inputs = getattr(message, "inputs", None)
        if self.tree is None:
            return self._skip("no configuration to rebuild it with")
        if inputs is None:
            return self._skip("does not name its inputs (recorded by an older build)")
        if message.seq == 0:  # a service's first output: its stage started fresh
            self.stage, self.synced, self.last_event = self._fresh(), True, None
        elif self.last_seq is not None and message.seq != self.last_seq + 1:
            self.synced = False
            self.report.gaps += 1
        self.last_seq = message.seq
        event_changed = inputs.get(EVENT_INPUT) != self.last_event
        fed: list[Message] = []
        for key in feed_order(inputs, self.spec.primary.TOPIC, event_changed):
            found = self.inputs.find(entry.cell, key, inputs[key], entry.index) if key in inputs else None
            if found is None:
                self.synced = False
                return self._skip(f"names a {key} the recording does not hold")
            fed.append(found)
        if event_changed and EVENT_INPUT in inputs:
            self.last_event = inputs[EVENT_INPUT]
            self.synced = True
            if self.stage is None:
                self.stage = self._fresh()
        if not self.synced or self.stage is None:
            return self._skip("the stage's state before it is unknown (recording begun mid-handover, or outputs lost)")
        rebuilt = None
        for input_message in fed:
            rebuilt = self.stage.on(input_message)
        self.report.stats.add(message, rebuilt, entry.log_time_ns)
        if self.report.stats.first is not None and self.report.first_index is None:
            self.report.first_index = entry.index

    def _skip(self, reason: str) -> None:
        self.report.skipped[reason] += 1


def check_recording(path: Path, *, tolerance: float = DEFAULT_TOLERANCE, overrides: Sequence[str] = (),
                    progress: bool = False) -> CheckReport:
    """Rebuild every checked stage of the recording at ``path`` and compare (see the module doc).

    ``overrides`` (``KEY=VALUE``, as ``--set``) change the recorded configuration of every
    service: the check then says whether, where and how much that changes the outputs.
    """
    recording = load_recording(path)
    report = CheckReport(str(path), tolerance)
    if recording.truncated:
        report.problems.append(recording.truncated)
    entries = _decode_all(recording.samples, report.problems)
    trees = _Trees(recording.metadata, overrides, report.problems)
    inputs = _Inputs(entries)
    runs: dict[tuple[str, str, str], _StageRun] = {}
    outputs = [(entry, spec) for entry in entries for spec in STAGES if entry.topic == spec.topic]
    bar = _progress(len(outputs), progress)
    try:
        for entry, spec in outputs:
            service = spec.service_of(entry.message)
            run = runs.get((entry.cell, spec.topic, service))
            if run is None:
                stage_report = StageReport(entry.cell, service, spec.topic, DiffStats(tolerance))
                report.stages.append(stage_report)
                run = runs[(entry.cell, spec.topic, service)] = _StageRun(spec, stage_report, trees.tree(service), inputs)
            run.check(entry)
            bar.update(1)
    finally:
        bar.close()
    if not outputs:
        report.problems.append("the recording holds no plan/hands, plan/grip or robot/command to check")
    return report


def _progress(total: int, enabled: bool):
    import sys

    from tqdm import tqdm

    return tqdm(total=total, desc="checking", unit=" msg", file=sys.stderr, disable=not enabled, leave=False)
