"""Recording bus traffic to MCAP, summarising and replaying it."""

from shared.recording.mcap_log import (
    LoggedSample,
    McapLog,
    RecordingError,
    RecordingSummary,
    read_samples,
    summarize,
)
from shared.recording.replay import replay, restamped

__all__ = [
    "LoggedSample",
    "McapLog",
    "RecordingError",
    "RecordingSummary",
    "read_samples",
    "replay",
    "restamped",
    "summarize",
]
