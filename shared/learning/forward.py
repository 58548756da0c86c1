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

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from handover_native import OnlineHsmm
from numpy.typing import NDArray
from scipy.special import logsumexp

from shared.learning.hsmm import DurationTable, HsmmParams

if TYPE_CHECKING:
    from shared.learning.readout import AffineReadout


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
    F_t and A_t (sums of the weights times the duration pmf and survival) are known up to
    that factor, and h_t = A_t / sum A_t exactly. Each step shifts the window by one and
    multiplies in the new emission.

    Probabilities, not log probabilities (as the batch :func:`forward`): each step's
    emissions are divided by their largest value and the weights by the last step's total,
    so the best hypotheses stay near 1 however long it runs; what underflows is over 300
    orders of magnitude below them. h_t equals the log-space recursion's to rounding: 1e-11
    on recorded handovers, 1e-10 with frames 30 std off in every feature (tests pin 1e-9),
    and beyond that both are limited by the rounding of the huge log-likelihoods themselves
    (~1e-14 x |log b|). The log-likelihood is accumulated from the scale factors. An
    observation impossible under every state (all weights zero, NaN or infinite) restarts
    the filter from the prior.

    The step is compiled (``native/``, ``handover_native.OnlineHsmm``): a few hundred
    multiply-adds cost numpy's per-call overhead, ~1 us a call, many times their
    arithmetic. Given the planner's ``readout``, :meth:`step_features` runs the readout, the
    step and GMR's mixture in that one call.
    """

    def __init__(self, params: HsmmParams, rate_hz: float, readout: AffineReadout | None = None) -> None:
        self.params = params
        self.rate_hz = rate_hz
        self.table = params.duration_table(rate_hz)
        self._core = OnlineHsmm(np.exp(self.table.log_pmf).tolist(), np.exp(self.table.log_survival).tolist(),
                                params.transition.tolist(), params.init.tolist(),
                                None if readout is None else readout.as_lists())

    def reset(self) -> None:
        self._core.reset()

    @property
    def log_likelihood(self) -> float:
        """log p(y_0..y_t) since the last reset (or restart)."""
        return float(self._core.log_likelihood)

    @property
    def state_bytes(self) -> int:
        return int(self._core.state_bytes)

    def step(self, log_b_t: NDArray[np.float64]) -> NDArray[np.float64]:
        """Consume one (K,) emission log-likelihood; return h_t (K,)."""
        return np.array(self._core.step(np.asarray(log_b_t, dtype=float).tolist()))

    def step_features(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Consume one raw feature vector (Din,) through the readout it was built with: h_t
        (K,) and GMR's output mixed by h_t (Dout,), in the output's own units."""
        h, out = self._core.step_features(x.tolist())
        return np.array(h), np.array(out)

    def readout(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The readout alone (no step): emission log-densities (K,), per-state outputs (K, Dout)."""
        log_b, per_state = self._core.readout(np.asarray(x, dtype=float).tolist())
        return np.array(log_b), np.array(per_state)
