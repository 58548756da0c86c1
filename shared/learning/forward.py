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


class OnlineForward:
    """One forward step per observation with O(K*D) work and memory, independent of t.

    State: ``weights[d, j]`` is proportional to S_{t-d}(j) prod_{s=t-d..t} b_j(y_s) for
    the last D segment starts (newest first), with one factor shared by every entry, so
    F_t and A_t (sums of the weights times the duration pmf and survival, stacked so one
    reduction yields both) are known up to that factor, and h_t = A_t / sum A_t exactly.
    Each step shifts the window by one and multiplies in the new emission.

    Why probabilities and not log probabilities (as the batch :func:`forward`): the step
    costs numpy's per-call overhead, not arithmetic (K x D is a few hundred numbers), and
    a log-space step needs two column-wise log-sum-exps, about three times the calls.
    Each step's emissions are divided by their largest value and the weights by the last
    step's total, so the best hypotheses stay near 1 however long it runs; what underflows
    is over 300 orders of magnitude below them. h_t equals the log-space recursion's to
    rounding: 1e-11 on recorded handovers, 1e-10 with frames 30 std off in every feature
    (tests pin 1e-9), and beyond that both are limited by the rounding of the huge
    log-likelihoods themselves (~1e-14 x |log b|). The log-likelihood is accumulated from
    the scale factors. An observation impossible under every state (all weights zero, or
    NaN) restarts the filter from the prior.
    """

    def __init__(self, params: HsmmParams, rate_hz: float) -> None:
        self.params = params
        self.rate_hz = rate_hz
        self.table = params.duration_table(rate_hz)
        self._end_and_survival = np.exp(np.stack([self.table.log_pmf, self.table.log_survival], axis=1))  # (D, 2, K)
        # (D, 1, K): the middle axis broadcasts against the stacked tables. Starts not seen yet
        # are zero, which adds nothing to F and A, so every step uses the whole window.
        shape = (self.table.max_steps, 1, params.n_states)
        self._weights, self._spare = np.zeros(shape), np.zeros(shape)  # the shifted window goes into the spare
        self._terms = np.empty_like(self._end_and_survival)
        self.reset()

    def reset(self) -> None:
        self._weights.fill(0.0)
        self._spare.fill(0.0)
        self._next_start = self.params.init.copy()
        self._log_last_total = 0.0
        self.log_likelihood = 0.0

    @property
    def state_bytes(self) -> int:
        return int(self._weights.nbytes + self._next_start.nbytes)

    def step(self, log_b_t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Consume one (K,) emission log-likelihood; return h_t (K,)."""
        peak = max(log_b_t.tolist())
        scale = np.exp(log_b_t - (peak + self._log_last_total))  # b_t / (max b_t x last total)
        older, weights = self._weights, self._spare
        np.multiply(older[:-1], scale, out=weights[1:])
        np.multiply(self._next_start, scale, out=weights[0])
        self._weights, self._spare = weights, older
        end, occupancy = np.add.reduce(np.multiply(weights, self._end_and_survival, out=self._terms), axis=0)
        total = sum(occupancy.tolist())
        if not (math.isfinite(total) and total > 0.0):  # impossible under every state: restart from the prior
            self.reset()
            return self.params.init.copy()
        self._log_last_total = math.log(total)
        self.log_likelihood += peak + self._log_last_total
        self._next_start = end @ self.params.transition
        return occupancy / total
