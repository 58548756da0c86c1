"""Replay re-stamping: each message's own age, or (live check) one shift for the whole recording."""

from __future__ import annotations

from pathlib import Path

import msgpack
import pytest

from shared.recording import LoggedSample, replay


def _frames(count: int) -> list[LoggedSample]:
    samples = []
    for i in range(count):
        stamp = 1000.0 + 0.02 * i
        payload = msgpack.packb({"v": 1, "seq": i, "stamp": stamp, "origin": stamp,
                                 "left": [1.0, 0.2, 1.0], "right": [1.0, -0.2, 1.0]})
        samples.append(LoggedSample("handover/c/mocap/receiver", int((stamp + 0.005) * 1e9), payload))
    return samples


@pytest.mark.parametrize("keep_spacing", [False, True])
def test_a_late_replay_keeps_stamp_spacing_only_when_asked(keep_spacing):
    now = [5000.0]
    stamps: list[float] = []

    def clock() -> float:
        now[0] += 0.013  # every call runs late
        return now[0]

    replay(_frames(6), lambda key, data: stamps.append(msgpack.unpackb(data)["stamp"]), clock=clock,
           sleep=lambda seconds: now.__setitem__(0, now[0] + seconds), keep_spacing=keep_spacing)
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    if keep_spacing:
        assert gaps == pytest.approx([0.02] * 5, abs=1e-9)
    else:
        assert not gaps == pytest.approx([0.02] * 5, abs=1e-6)


def test_replay_check_without_sources_only_is_refused_before_touching_the_bus(capsys):
    from services.cli.app import main

    golden = Path(__file__).resolve().parents[1] / "golden" / "hsmm-clothes.mcap"
    assert main(["replay", str(golden), "--check", "--connect", "tcp/127.0.0.1:1"]) == 2
    assert "--check compares live outputs with recorded ones: it needs --sources-only" in capsys.readouterr().err
