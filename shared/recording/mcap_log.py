"""MCAP files of bus traffic: one channel per key, payloads kept byte for byte.

The recorder is a lenient observer: it stores every sample it sees, valid or
not, exactly as it arrived (message encoding ``msgpack``, no schema), so a
recording is evidence, not an interpretation. Decoding happens on reading.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from shared.contract import decode_for_key
from shared.errors import ContractError, HandoverError

MESSAGE_ENCODING = "msgpack"
PROFILE = "handover"


class RecordingError(HandoverError):
    """A recording cannot be written or read."""


@dataclass(frozen=True)
class LoggedSample:
    """One recorded sample: key, receive time [ns since epoch], raw payload."""

    key: str
    log_time_ns: int
    data: bytes


class McapLog:
    """Appends samples to an MCAP file; thread-safe (Zenoh callbacks come from many threads)."""

    def __init__(self, path: Path, *, chunk_size: int = 64 * 1024) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._stream = self.path.open("wb")
        except OSError as error:
            raise RecordingError(f"cannot write recording {self.path}: {error.strerror}") from None
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library="handover")
        self._channels: dict[str, int] = {}
        self._lock = threading.Lock()
        self.count = 0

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
        """A metadata record (outside the chunks, on disk at once: a killed recorder keeps it)."""
        with self._lock:
            self._writer.add_metadata(name, metadata)
            self._stream.flush()

    def close(self) -> None:
        with self._lock:
            if self._stream.closed:
                return
            self._writer.finish()
            self._stream.close()


def read_samples(path: Path, keys: str | None = None) -> Iterator[LoggedSample]:
    """Samples in log-time order, optionally only keys matching a key expression."""
    from zenoh import KeyExpr

    selector = KeyExpr(keys) if keys else None
    try:
        with Path(path).open("rb") as stream:
            for _, channel, message in make_reader(stream).iter_messages(log_time_order=True):
                if selector is None or selector.intersects(KeyExpr(channel.topic)):
                    yield LoggedSample(channel.topic, message.log_time, bytes(message.data))
    except OSError as error:
        raise RecordingError(f"cannot read recording {path}: {error.strerror}") from None
    except (McapError, ValueError, EOFError) as error:
        raise RecordingError(f"{path} is not a readable MCAP recording: {error}") from None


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
    summary = RecordingSummary(str(path))
    for sample in read_samples(path):
        channel = summary.channels.setdefault(sample.key, ChannelSummary(first_ns=sample.log_time_ns))
        channel.messages += 1
        channel.last_ns = sample.log_time_ns
        try:
            decode_for_key(sample.key, sample.data)
        except ContractError:
            channel.invalid += 1
    return summary
