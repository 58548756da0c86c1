"""Recording bus traffic to MCAP, summarising and replaying it.

``check`` (the recording as a regression test), ``live_check`` and
``foxglove_export`` are imported by name: they load every stage's dependencies.
"""

from shared.recording.mcap_log import (
    LoggedSample,
    McapLog,
    RecordingError,
    RecordingSummary,
    read_samples,
    summarize,
)
from shared.recording.reading import Recording, load_recording
from shared.recording.replay import replay, restamped

__all__ = [
    "LoggedSample",
    "McapLog",
    "Recording",
    "RecordingError",
    "RecordingSummary",
    "load_recording",
    "read_samples",
    "replay",
    "restamped",
    "summarize",
]
