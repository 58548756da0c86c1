"""Reading a whole recording leniently: every message and metadata record that is there.

A recorder that was killed leaves a file without its summary and end, and its last
chunk cut short. Reading sequentially from the start recovers everything before the
cut; the recording then says what is missing instead of refusing to open.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, DataEnd, Message, Metadata
from mcap.stream_reader import StreamReader

from shared.recording.mcap_log import LoggedSample, RecordingError


@dataclass
class Recording:
    """Samples in the order the recorder wrote them, metadata by name, and what was cut off."""

    path: Path
    samples: list[LoggedSample] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    truncated: str | None = None
    """Why reading stopped early (None for a complete file)."""


def load_recording(path: Path) -> Recording:
    """Everything readable in ``path``; RecordingError only when nothing can be read at all."""
    recording = Recording(Path(path))
    topics: dict[int, str] = {}
    complete = False
    try:
        with recording.path.open("rb") as stream:
            for record in StreamReader(stream, record_size_limit=1 << 28).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    topic = topics.get(record.channel_id)
                    if topic is not None:
                        recording.samples.append(LoggedSample(topic, record.log_time, bytes(record.data)))
                elif isinstance(record, Metadata):
                    recording.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, DataEnd):
                    complete = True
    except OSError as error:
        raise RecordingError(f"cannot read recording {path}: {error.strerror}") from None
    except Exception as error:  # the mcap library raises many types on a cut or damaged file
        if not recording.samples and not recording.metadata:
            raise RecordingError(f"{path} is not a readable MCAP recording: {error or type(error).__name__}") from None
        recording.truncated = (f"{path} ends early ({type(error).__name__}: {error}); read the "
                               f"{len(recording.samples)} messages before the cut (a recorder that was killed "
                               "leaves such a file)")
        return recording
    if not complete:
        recording.truncated = (f"{path} ends without the MCAP data end (a recorder that was killed leaves such "
                               f"a file); read the {len(recording.samples)} messages it holds")
    return recording
