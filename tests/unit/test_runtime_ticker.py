"""Ticker: fixed-rate ticks, catching up when briefly held up, re-anchoring when far behind,
and the real-time factor it reports."""

from __future__ import annotations

import pytest

from shared import runtime
from shared.bus import Counters
from shared.errors import ConfigError
from shared.runtime import ControlConfig, Ticker


class FakeClock:
    def __init__(self) -> None:
        self.now_s = 100.0

    def __call__(self) -> float:
        return self.now_s


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> FakeClock:
    fake = FakeClock()
    monkeypatch.setattr(runtime.time, "monotonic", fake)
    return fake


def _run(ticker: Ticker, clock: FakeClock, ticks: int, work_s: float, held_up: dict[int, float] | None = None) -> int:
    """Each tick works ``work_s`` (and tick i ``held_up[i]`` more), then waits for the next
    deadline if there is time; the times the schedule re-anchored."""
    skipped = 0
    for tick in range(ticks):
        clock.now_s += work_s + (held_up or {}).get(tick, 0.0)
        skipped += ticker.advance()
        clock.now_s = max(clock.now_s, ticker.next_s)
    return skipped


def test_a_loop_that_keeps_its_rate_runs_in_real_time(clock):
    ticker = Ticker(0.01)
    assert _run(ticker, clock, 100, work_s=0.004) == 0
    assert ticker.real_time_factor == pytest.approx(1.0)


def test_a_loop_whose_work_outlasts_its_period_reports_how_much_slower_it_runs(clock):
    ticker = Ticker(0.01)
    late = _run(ticker, clock, 100, work_s=0.025)
    assert late > 0  # it re-anchored rather than bunching up
    assert ticker.real_time_factor == pytest.approx(0.4, abs=0.01)  # 10 ms of ticks per 25 ms


def test_a_loop_held_up_for_a_moment_catches_up_and_skips_nothing(clock):
    ticker = Ticker(0.001, catch_up_s=0.02)
    behind = []
    for tick in range(100):
        clock.now_s += 0.0004 + (0.008 if tick == 10 else 0.0)  # one tick held up for 8 periods
        assert not ticker.advance()
        behind.append(ticker.behind)
        clock.now_s = max(clock.now_s, ticker.next_s)
    # 8.4 ms behind, each tick after it gains 0.6 ms on the clock: about a dozen run at once
    assert 10 <= sum(behind) <= 13
    assert not behind[-1]
    assert ticker.real_time_factor == pytest.approx(1.0)


def test_a_loop_held_up_longer_than_it_may_catch_up_skips_once(clock):
    ticker = Ticker(0.001, catch_up_s=0.02)
    assert _run(ticker, clock, 100, work_s=0.0004, held_up={10: 0.05}) == 1
    assert not ticker.behind
    assert ticker.real_time_factor < 0.7  # the 50 ms went by without ticks


def test_without_room_to_catch_up_a_tick_late_by_more_than_a_period_skips(clock):
    """The default, for a loop that must not bunch up (the Franka driver's): one period."""
    ticker = Ticker(0.001)
    assert _run(ticker, clock, 100, work_s=0.0004, held_up={10: 0.008}) == 1


def test_catching_up_does_not_hide_a_loop_that_is_too_slow(clock):
    ticker = Ticker(0.01, catch_up_s=0.05)
    assert _run(ticker, clock, 100, work_s=0.025) > 0
    assert ticker.real_time_factor == pytest.approx(0.4, abs=0.02)


def test_a_service_counts_the_ticks_it_ran_late_apart_from_those_it_skipped(clock):
    counters = Counters()
    ticker = Ticker(0.001, catch_up_s=0.02)
    for tick in range(100):
        clock.now_s += 0.0004 + {10: 0.008, 50: 0.05}.get(tick, 0.0)  # caught up, then too far behind
        ticker.advance_counted(counters)
        clock.now_s = max(clock.now_s, ticker.next_s)
    counts = counters.snapshot()
    assert counts["overruns"] == 1
    assert 10 <= counts["late_ticks"] <= 13  # the ticks after the 8 ms hold-up, none after the 50 ms one


@pytest.mark.parametrize("catch_up_s", [-0.01, 1.5, float("nan")])
def test_a_catch_up_outside_zero_to_one_second_is_refused_and_named(catch_up_s):
    with pytest.raises(ConfigError, match="control.catch_up_s"):
        ControlConfig(catch_up_s=catch_up_s)
