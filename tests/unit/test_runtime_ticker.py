"""Ticker: fixed-rate ticks, re-anchoring when late, and the real-time factor it reports."""

from __future__ import annotations

import pytest

from shared import runtime
from shared.runtime import Ticker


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


def _run(ticker: Ticker, clock: FakeClock, ticks: int, work_s: float) -> int:
    """Each tick works ``work_s``, then waits for the next deadline if there is time; the late ticks."""
    late = 0
    for _ in range(ticks):
        clock.now_s += work_s
        late += ticker.advance()
        clock.now_s = max(clock.now_s, ticker.next_s)
    return late


def test_a_loop_that_keeps_its_rate_runs_in_real_time(clock):
    ticker = Ticker(0.01)
    assert _run(ticker, clock, 100, work_s=0.004) == 0
    assert ticker.real_time_factor == pytest.approx(1.0)


def test_a_loop_whose_work_outlasts_its_period_reports_how_much_slower_it_runs(clock):
    ticker = Ticker(0.01)
    late = _run(ticker, clock, 100, work_s=0.025)
    assert late > 0  # it re-anchored rather than bunching up
    assert ticker.real_time_factor == pytest.approx(0.4, abs=0.01)  # 10 ms of ticks per 25 ms
