"""Explicit-duration HSMM forward (batch and online) and backward recursions, in log space.

Notation (t = 0..T-1): S_t(j) is the probability that a segment of state j starts at t
given y_{<t}; F_t(j) that a segment of j ends at t, with y_{<=t}; A_t(j) that the segment
covering t is in state j. With p_j(d) the duration pmf and s_j(u) = sum_{d>=u} p_j(d):

    F_t(j) = sum_{d=1..min(D,t+1)} S_{t-d+1}(j) p_j(d)  prod_{s=t-d+1..t} b_j(y_s)
    A_t(j) = sum_{u=1..min(D,t+1)} S_{t-u+1}(j) s_j(u)  prod_{s=t-u+1..t} b_j(y_s)
    S_0 = pi,   S_{t+1}(j) = sum_i F_t(i) T_ij

The filtered state probability h_t = A_t / sum A_t weights GMR. Paper Eq. 3 collapses the
sum over segment starts; this is the full recursion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.special import logsumexp

from shared.learning.hsmm import DurationTable, HsmmParams


@dataclass(frozen=True)
class ForwardResult:
    """Batch forward quantities (absolute log probabilities) and the sequence log-likelihood."""

    log_start: NDArray[np.float64]
    log_end: NDArray[np.float64]
    log_occupancy: NDArray[np.float64]
    log_likelihood: float

    @property
    def state_probabilities(self) -> NDArray[np.float64]:
        """(T, K) filtered h_t."""
        return np.exp(self.log_occupancy - logsumexp(self.log_occupancy, axis=1, keepdims=True))


def _log_transition(params: HsmmParams) -> NDArray[np.float64]:
    with np.errstate(divide="ignore"):
        return np.log(params.transition)


def _log_init(params: HsmmParams) -> NDArray[np.float64]:
    with np.errstate(divide="ignore"):
        return np.log(params.init)


def forward(params: HsmmParams, log_b: NDArray[np.float64], table: DurationTable) -> ForwardResult:
    """Batch forward over emission log-likelihoods ``log_b`` (T, K)."""
    n_t, k = log_b.shape
    log_t = _log_transition(params)
    cum = np.vstack([np.zeros((1, k)), np.cumsum(log_b, axis=0)])
    log_s, log_f, log_a = (np.empty((n_t, k)) for _ in range(3))
    for t in range(n_t):
        log_s[t] = _log_init(params) if t == 0 else logsumexp(log_f[t - 1][:, None] + log_t, axis=0)
        n = min(table.max_steps, t + 1)
        starts = t + 1 - np.arange(1, n + 1)
        base = log_s[starts] + cum[t + 1] - cum[starts]
        log_f[t] = logsumexp(base + table.log_pmf[:n], axis=0)
        log_a[t] = logsumexp(base + table.log_survival[:n], axis=0)
    return ForwardResult(log_s, log_f, log_a, float(logsumexp(log_a[-1])))


def backward(params: HsmmParams, log_b: NDArray[np.float64], table: DurationTable) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(log B*_t, log B_t): likelihood of y_{t..} given a segment starts at t, and of
    y_{t+1..} given a segment ends at t. The last segment is right-censored (survival)."""
    n_t, k = log_b.shape
    log_t = _log_transition(params)
    cum = np.vstack([np.zeros((1, k)), np.cumsum(log_b, axis=0)])
    log_bstar, log_bend = np.empty((n_t, k)), np.zeros((n_t, k))
    for t in range(n_t - 1, -1, -1):
        if t < n_t - 1:
            log_bend[t] = logsumexp(log_t + log_bstar[t + 1][None, :], axis=1)
        n_full = min(table.max_steps, n_t - 1 - t)
        ends = t + np.arange(n_full)
        terms = [cum[ends + 1] - cum[t] + table.log_pmf[:n_full] + log_bend[ends]]
        if n_t - t <= table.max_steps:
            terms.append((cum[n_t] - cum[t] + table.log_survival[n_t - t - 1])[None, :])
        log_bstar[t] = logsumexp(np.vstack(terms), axis=0)
    return log_bstar, log_bend


def _logsumexp_rows(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """log sum exp over axis 0, overwriting ``x`` (the online step's scratch); scipy's generic
    version costs ~20x more per online step. Falls back to scipy where a column holds no finite
    value (its answer is -inf). The ufuncs are called directly (``np.maximum.reduce`` is what
    ``x.max`` runs, minus its wrapper): same arithmetic in the same order, fewer microseconds."""
    peak = np.maximum.reduce(x, axis=0)
    if not math.isfinite(np.add.reduce(peak, axis=None)):
        return logsumexp(x, axis=0)
    np.subtract(x, peak, out=x)
    np.exp(x, out=x)
    total = np.add.reduce(x, axis=0)
    np.log(total, out=total)
    total += peak
    return total


def _logsumexp_small(values: list[float]) -> float:
    """log sum exp of a few floats (one per state) in plain Python: cheaper than any array call.
    NaN when every value is -inf, like the caller's impossible-observation case."""
    peak = max(values)
    return peak + math.log(sum(math.exp(v - peak) for v in values)) if math.isfinite(peak) else math.nan


class OnlineForward:
    """One forward step per observation with O(K*D) work and memory, independent of t.

    State: ``base[d]`` = log S_{t-d}(j) + sum_{s=t-d..t} log b_j(y_s) for the last D
    segment starts (newest first), updated each step (shift by one, add the new emission)
    instead of re-summing the window. Values are kept relative to the running
    log-likelihood, so nothing drifts however long it runs. The duration pmf and survival
    tables are stacked so one reduction yields both F_t and A_t.

    Per-step cost is numpy's per-call overhead, not arithmetic (K x D is a few hundred
    numbers), so the step makes as few calls as it can and allocates no large temporaries:
    the shifted window is written into a second buffer (the two swap roles each step, no
    overlapping copy) and the reductions run in preallocated scratch arrays.
    """

    def __init__(self, params: HsmmParams, rate_hz: float) -> None:
        self.params = params
        self.rate_hz = rate_hz
        self.table = params.duration_table(rate_hz)
        self._log_t = _log_transition(params)
        self._log_pi = _log_init(params)
        self._log_end_and_survival = np.stack([self.table.log_pmf, self.table.log_survival], axis=1)  # (D, 2, K)
        shape = (self.table.max_steps, params.n_states)
        self._base, self._spare = np.zeros(shape), np.zeros(shape)
        self._window_terms = np.empty_like(self._log_end_and_survival)
        self._transition_terms = np.empty_like(self._log_t)
        self.reset()

    def reset(self) -> None:
        self._seen = 0
        self._next_start = self._log_pi.copy()
        self._last_c = 0.0
        self.log_likelihood = 0.0

    @property
    def state_bytes(self) -> int:
        return int(self._base.nbytes + self._next_start.nbytes)

    def step(self, log_b_t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Consume one (K,) emission log-likelihood; return h_t (K,)."""
        n = self._seen = min(self._seen + 1, self.table.max_steps)
        older, base = self._base, self._spare
        np.add(older[: n - 1], log_b_t - self._last_c, out=base[1:n])  # older starts: rescale by the last step's c
        np.add(self._next_start, log_b_t, out=base[0])
        self._base, self._spare = base, older
        terms = np.add(base[:n, None, :], self._log_end_and_survival[:n], out=self._window_terms[:n])
        log_end, log_occ = _logsumexp_rows(terms)
        c = _logsumexp_small(log_occ.tolist())
        if not math.isfinite(c):  # observation impossible under every state: restart from the prior
            self.reset()
            return self.params.init.copy()
        self.log_likelihood += c
        self._last_c = c
        self._next_start = _logsumexp_rows(np.add((log_end - c)[:, None], self._log_t, out=self._transition_terms))
        return np.exp(log_occ - c)
