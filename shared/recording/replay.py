"""Replaying a recording onto the bus with its original timing.

Valid messages are re-stamped so that each keeps the age it had when it was
recorded: live services would otherwise drop a replay as stale. Invalid
payloads are replayed byte for byte, exactly as they were seen.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import replace

from shared.contract import decode_for_key, encode
from shared.errors import ConfigError, ContractError
from shared.recording.mcap_log import LoggedSample


def restamped(sample: LoggedSample, now_s: float) -> bytes:
    """The payload with ``stamp`` and ``origin`` moved as if it were logged at ``now_s``."""
    try:
        message = decode_for_key(sample.key, sample.data)
    except ContractError:
        return sample.data
    shift_s = now_s - sample.log_time_ns / 1e9
    return encode(replace(message, stamp=message.stamp + shift_s, origin=message.origin + shift_s))


def replay(
    samples: Iterable[LoggedSample],
    put: Callable[[str, bytes], None],
    *,
    speed: float = 1.0,
    should_stop: Callable[[], bool] = lambda: False,
    clock: Callable[[], float] = time.time,
    sleep: Callable[[float], None] = time.sleep,
    sent_hook: Callable[[LoggedSample, bytes], None] = lambda sample, payload: None,
    keep_spacing: bool = False,
) -> int:
    """Publish samples through ``put`` at ``speed`` times real time; returns how many were sent.

    ``sent_hook`` sees each sample with the payload that went out (the live check maps
    re-stamped origins back to recorded ones with it). With ``keep_spacing`` every message
    is moved by the same shift (now minus the first log time), so stamps keep their
    recorded spacing exactly even when the replay runs late; a late message only looks
    older. Without it, each message keeps the age it had when it was recorded."""
    if not speed > 0:
        raise ConfigError(f"--speed must be > 0, got {speed}")
    sent = 0
    start_wall_s = clock()
    first_log_s: float | None = None
    for sample in samples:
        if should_stop():
            break
        log_s = sample.log_time_ns / 1e9
        first_log_s = log_s if first_log_s is None else first_log_s
        delay_s = start_wall_s + (log_s - first_log_s) / speed - clock()
        if delay_s > 0:
            sleep(delay_s)
        now_s = clock()
        payload = restamped(sample, start_wall_s + (log_s - first_log_s) if keep_spacing else now_s)
        put(sample.key, payload)
        sent_hook(sample, payload)
        sent += 1
    return sent
