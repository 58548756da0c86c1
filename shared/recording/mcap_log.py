"""MCAP files of bus traffic: one channel per key, payloads kept byte for byte.

The recorder is a lenient observer: it stores every sample it sees, valid or
not, exactly as it arrived (message encoding ``msgpack``, no schema), so a
recording is evidence, not an interpretation. Decoding happens on reading.

Nothing acknowledged is lost when the recorder dies: messages are written as
records of their own (no chunks, which would sit in memory until full) and the
file is handed to the operating system at least every ``flush_period_s``, so a
``kill -9`` loses at most that much. Such a file lacks the MCAP summary and
footer; reading stops at the last whole record and says the file was truncated.
An existing recording is never overwritten: it is kept under a numbered name.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import EndOfFile, InvalidMagic, McapError
from mcap.reader import NonSeekingReader
from mcap.writer import CompressionType, Writer

from shared.contract import decode_for_key
from shared.errors import ContractError, HandoverError

MESSAGE_ENCODING = "msgpack"
MAGIC = b"\x89MCAP0\r\n"
PROFILE = "handover"
LOG = logging.getLogger(__name__)


class RecordingError(HandoverError):
    """A recording cannot be written or read."""


@dataclass(frozen=True)
class LoggedSample:
    """One recorded sample: key, receive time [ns since epoch], raw payload."""

    key: str
    log_time_ns: int
    data: bytes


class McapLog:
    """Appends samples to an MCAP file; thread-safe (Zenoh callbacks come from many threads).

    Unchunked and uncompressed on purpose (see the module docstring): what was written
    reaches the operating system within ``flush_period_s`` and survives the process.
    """

    def __init__(self, path: Path, *, flush_period_s: float = 0.2) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.kept_previous = keep_previous(self.path)
        try:
            self._stream = self.path.open("wb")
        except OSError as error:
            raise RecordingError(f"cannot write recording {self.path}: {error.strerror}") from None
        self._writer = Writer(self._stream, use_chunking=False, compression=CompressionType.NONE)
        self._writer.start(profile=PROFILE, library="handover")
        self._channels: dict[str, int] = {}
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self.count = 0
        self._flusher = threading.Thread(target=self._flush_every, args=(flush_period_s,),
                                         name="mcap-flush", daemon=True)
        self._flusher.start()

    def _flush_every(self, period_s: float) -> None:
        while not self._closed.wait(period_s):
            with self._lock:
                if not self._stream.closed:
                    self._stream.flush()

    def write(self, sample: LoggedSample) -> None:
        with self._lock:
            channel = self._channels.get(sample.key)
            if channel is None:
                channel = self._writer.register_channel(sample.key, MESSAGE_ENCODING, schema_id=0)
                self._channels[sample.key] = channel
            self._writer.add_message(
                channel, log_time=sample.log_time_ns, data=sample.data,
                publish_time=sample.log_time_ns, sequence=self.count,
            )
            self.count += 1

    def write_metadata(self, name: str, metadata: dict[str, str]) -> None:
        """A metadata record, on disk at once: a killed recorder keeps it."""
        with self._lock:
            self._writer.add_metadata(name, metadata)
            self._stream.flush()

    def close(self) -> None:
        self._closed.set()
        with self._lock:
            if self._stream.closed:
                return
            self._writer.finish()
            self._stream.close()


def keep_previous(path: Path) -> Path | None:
    """Move a non-empty file at ``path`` to ``<stem>.<n><suffix>`` (the first free n)."""
    if not path.is_file() or path.stat().st_size == 0:
        return None
    n = 1
    while (kept := path.with_name(f"{path.stem}.{n}{path.suffix}")).exists():
        n += 1
    path.rename(kept)
    LOG.warning("kept the previous recording %s as %s", path, kept)
    return kept


def read_samples(path: Path, keys: str | None = None) -> Iterator[LoggedSample]:
    """Samples in log-time order, optionally only keys matching a key expression.

    A recording cut short (its writer killed) yields every whole record before the cut.
    """
    samples, _ = read_recording(path, keys)
    yield from samples


def read_recording(path: Path, keys: str | None = None) -> tuple[list[LoggedSample], bool]:
    """All samples in log-time order and whether the file ended early (no MCAP footer)."""
    from zenoh import KeyExpr

    selector = KeyExpr(keys) if keys else None
    samples: list[LoggedSample] = []
    truncated = False
    try:
        with Path(path).open("rb") as stream:
            messages = NonSeekingReader(stream).iter_messages(log_time_order=False)
            try:
                for _, channel, message in messages:
                    if selector is None or selector.intersects(KeyExpr(channel.topic)):
                        samples.append(LoggedSample(channel.topic, message.log_time, bytes(message.data)))
            except InvalidMagic:
                raise
            except (EndOfFile, McapError, ValueError, EOFError) as error:
                if stream.tell() <= len(MAGIC):
                    raise RecordingError(f"{path} is not a readable MCAP recording: {error}") from None
                truncated = True
    except OSError as error:
        raise RecordingError(f"cannot read recording {path}: {error.strerror}") from None
    except (McapError, ValueError, EOFError) as error:
        raise RecordingError(f"{path} is not a readable MCAP recording: {error}") from None
    samples.sort(key=lambda sample: sample.log_time_ns)
    return samples, truncated


@dataclass
class ChannelSummary:
    messages: int = 0
    invalid: int = 0
    first_ns: int = 0
    last_ns: int = 0


@dataclass
class RecordingSummary:
    """What ``handover info`` prints: per key counts, invalid payloads, duration."""

    path: str
    channels: dict[str, ChannelSummary] = field(default_factory=dict)
    truncated: bool = False  # the writer died: no MCAP footer, the last partial record is gone

    @property
    def messages(self) -> int:
        return sum(c.messages for c in self.channels.values())

    @property
    def duration_s(self) -> float:
        if not self.channels:
            return 0.0
        first = min(c.first_ns for c in self.channels.values())
        last = max(c.last_ns for c in self.channels.values())
        return (last - first) / 1e9

    def as_dict(self) -> dict:
        return {
            "path": self.path,
            "messages": self.messages,
            "duration_s": round(self.duration_s, 3),
            "truncated": self.truncated,
            "channels": {
                key: {"messages": c.messages, "invalid": c.invalid,
                      "rate_hz": round(_rate(c), 2)}
                for key, c in sorted(self.channels.items())
            },
        }


def _rate(channel: ChannelSummary) -> float:
    span_s = (channel.last_ns - channel.first_ns) / 1e9
    return (channel.messages - 1) / span_s if channel.messages > 1 and span_s > 0 else 0.0


def summarize(path: Path) -> RecordingSummary:
    """Count messages per key and check each payload against the contract."""
    samples, truncated = read_recording(path)
    summary = RecordingSummary(str(path), truncated=truncated)
    for sample in samples:
        channel = summary.channels.setdefault(sample.key, ChannelSummary(first_ns=sample.log_time_ns))
        channel.messages += 1
        channel.last_ns = sample.log_time_ns
        try:
            decode_for_key(sample.key, sample.data)
        except ContractError:
            channel.invalid += 1
    return summary
