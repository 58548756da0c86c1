"""MCAP files that survive their writer: flushed while open, read when cut short, never overwritten."""

from __future__ import annotations

import shutil
import time

import pytest

from shared.recording import LoggedSample, McapLog, RecordingError
from shared.recording.mcap_log import read_recording


def _write(log: McapLog, count: int) -> None:
    for i in range(count):
        log.write(LoggedSample(f"handover/c/k{i % 3}", 1_000 + i, bytes([i % 256]) * 40))


def test_an_open_recording_is_readable_up_to_its_last_flush(tmp_path):
    log = McapLog(tmp_path / "open.mcap", flush_period_s=0.05)
    try:
        _write(log, 500)
        time.sleep(0.3)
        shutil.copy(tmp_path / "open.mcap", tmp_path / "copy.mcap")  # what a kill -9 leaves
    finally:
        log.close()
    samples, truncated = read_recording(tmp_path / "copy.mcap")
    assert truncated and len(samples) == 500
    assert [s.log_time_ns for s in samples] == list(range(1_000, 1_500))
    complete, truncated = read_recording(tmp_path / "open.mcap")
    assert not truncated and len(complete) == 500


def test_a_record_cut_in_half_is_left_out_and_the_rest_kept(tmp_path):
    log = McapLog(tmp_path / "a.mcap")
    _write(log, 50)
    log.close()
    data = (tmp_path / "a.mcap").read_bytes()
    samples, _ = read_recording(tmp_path / "a.mcap")
    end_of_messages = data.index(samples[-1].data) + len(samples[-1].data)
    (tmp_path / "cut.mcap").write_bytes(data[: end_of_messages - 10])
    cut, truncated = read_recording(tmp_path / "cut.mcap")
    assert truncated and len(cut) == 49 and cut == samples[:49]


def test_what_is_not_an_mcap_is_refused(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"not an mcap file at all")
    with pytest.raises(RecordingError, match="not a readable MCAP"):
        read_recording(tmp_path / "x.mcap")


def test_an_existing_recording_is_kept_under_a_numbered_name(tmp_path):
    path = tmp_path / "cell0.mcap"
    for count in (3, 4, 5):
        log = McapLog(path)
        _write(log, count)
        log.close()
    assert [len(read_recording(p)[0]) for p in (tmp_path / "cell0.1.mcap", tmp_path / "cell0.2.mcap", path)] == [3, 4, 5]
