"""Fitting an HSMM: supervised from phase labels, then optional EM refinement.

Supervised fitting is the paper's path (each phase is labelled). EM (explicit-duration
forward-backward) refines a model, or fits sequences that have no labels, starting from
the supervised estimate so states keep their reach/transfer/retreat meaning.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.special import logsumexp

from shared.errors import ModelError
from shared.learning.forward import backward, forward
from shared.learning.hsmm import HsmmParams


@dataclass(frozen=True)
class FitOptions:
    """Regularisation shared by both fits. ``cov_reg`` is a ridge added to every covariance
    in z-scored units; it is large on purpose: 20 demonstrations cannot pin down 21-D full
    covariances, and shrinkage made closed-loop held-out errors 3x smaller (docs/learning.md)."""

    n_states: int = 3
    cov_reg: float = 1.0
    transition_prior: float = 0.01
    init_prior: float = 0.01
    min_duration_std_s: float = 0.05

    def __post_init__(self) -> None:
        if self.n_states < 1 or self.cov_reg <= 0 or self.transition_prior < 0 or self.min_duration_std_s <= 0:
            raise ValueError("n_states >= 1, cov_reg > 0, transition_prior >= 0, min_duration_std_s > 0 required")


def _row_normalise(counts: NDArray[np.float64], prior: float, zero_diagonal: bool) -> NDArray[np.float64]:
    out = counts + prior
    if zero_diagonal and out.shape[0] > 1:
        np.fill_diagonal(out, 0.0)
    sums = out.sum(axis=1, keepdims=True)
    uniform = np.ones_like(out) - (np.eye(out.shape[0]) if zero_diagonal and out.shape[0] > 1 else 0.0)
    return np.where(sums > 0, out / np.where(sums > 0, sums, 1.0), uniform / uniform.sum(axis=1, keepdims=True))


def _gaussians(data: NDArray[np.float64], weights: NDArray[np.float64], reg: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weighted means and ridge-regularised covariances; weights (T, K)."""
    total = weights.sum(axis=0)
    if np.any(total <= 1.0):
        raise ModelError(f"a state has (almost) no data: weights per state {np.round(total, 2).tolist()}")
    means = (weights.T @ data) / total[:, None]
    covs = np.empty((weights.shape[1], data.shape[1], data.shape[1]))
    for k in range(weights.shape[1]):
        diff = data - means[k]
        covs[k] = (weights[:, k, None] * diff).T @ diff / total[k] + reg * np.eye(data.shape[1])
    return means, covs


def fit_supervised(sequences: Sequence[NDArray[np.float64]], labels: Sequence[NDArray[np.int64]], rate_hz: float,
                   options: FitOptions | None = None) -> HsmmParams:
    """Emissions from labelled frames, durations from labelled runs (seconds), transitions
    from consecutive runs, initial distribution from first labels."""
    opts = options or FitOptions()
    k = opts.n_states
    if len(sequences) != len(labels) or not sequences:
        raise ModelError("need one label array per sequence and at least one sequence")
    data = np.concatenate(sequences)
    lab = np.concatenate(labels)
    means, covs = _gaussians(data, np.eye(k)[lab], opts.cov_reg)
    durations: list[list[float]] = [[] for _ in range(k)]
    trans = np.zeros((k, k))
    init = np.zeros(k)
    for seq_labels in labels:
        runs = [(int(seq_labels[a]), b - a) for a, b in _label_runs(seq_labels)]
        init[runs[0][0]] += 1
        for (state, length), (nxt, _) in zip(runs, runs[1:] + [(None, 0)]):
            durations[state].append(length / rate_hz)
            if nxt is not None:
                trans[state, nxt] += 1
    empty = [i for i in range(k) if not durations[i]]
    if empty:
        raise ModelError(f"states {empty} never labelled; cannot fit their durations")
    dur_mean = np.array([np.mean(d) for d in durations])
    dur_std = np.array([max(float(np.std(d)), opts.min_duration_std_s) for d in durations])
    return HsmmParams(_row_normalise(init[None], opts.init_prior, False)[0], _row_normalise(trans, opts.transition_prior, True),
                      means, covs, dur_mean, dur_std)


def split_phases(labels: NDArray[np.int64], per_phase: int) -> NDArray[np.int64]:
    """Sub-state labels: each run of phase ``p`` cut into ``per_phase`` equal spans in time,
    labelled ``p * per_phase`` .. ``p * per_phase + per_phase - 1``.

    Why: GMR gives one affine map per state, and covariance shrinkage makes it nearly the
    state's mean velocity, so a single reach state moves at the reach's *mean* speed all the
    way. A person's reach is bell-shaped, starting slow and peaking mid-way; several spans
    per phase let the model learn that shape (docs/learning.md has the numbers).
    :func:`sub_state_phases` gives the phase each resulting state belongs to."""
    if per_phase < 1:
        raise ModelError(f"per_phase must be >= 1, got {per_phase}")
    out = np.empty_like(labels)
    for a, b in _label_runs(labels):
        span = np.minimum((np.arange(b - a) * per_phase) // (b - a), per_phase - 1)
        out[a:b] = int(labels[a]) * per_phase + span
    return out


def sub_state_phases(n_phases: int, per_phase: int) -> NDArray[np.int64]:
    """(n_phases * per_phase,) the phase of each state :func:`split_phases` labels."""
    return np.repeat(np.arange(n_phases), per_phase)


def _label_runs(labels: NDArray[np.int64]) -> list[tuple[int, int]]:
    """[start, stop) runs of equal labels."""
    change = np.flatnonzero(np.diff(labels)) + 1
    bounds = np.concatenate([[0], change, [len(labels)]])
    return list(zip(bounds[:-1].tolist(), bounds[1:].tolist()))


def fit_em(params: HsmmParams, sequences: Sequence[NDArray[np.float64]], rate_hz: float, iterations: int,
           options: FitOptions | None = None, tol: float = 1e-4,
           progress: Callable[[int, float], None] | None = None) -> tuple[HsmmParams, list[float]]:
    """Baum-Welch for the explicit-duration HSMM; returns the model and the total
    log-likelihood before each update (non-decreasing up to the regularisation)."""
    opts = options or FitOptions()
    history: list[float] = []
    for it in range(iterations):
        stats = [_expectations(params, x, rate_hz) for x in sequences]
        total = float(sum(s[0] for s in stats))
        history.append(total)
        if progress is not None:
            progress(it, total)
        if len(history) > 1 and abs(history[-1] - history[-2]) < tol * abs(history[-2]):
            break
        gamma = np.concatenate([s[1] for s in stats])
        means, covs = _gaussians(np.concatenate(sequences), gamma, opts.cov_reg)
        trans = sum(s[2] for s in stats)
        init = sum(s[3] for s in stats)
        dur = sum(s[4] for s in stats)
        d_s = np.arange(1, dur.shape[0] + 1)[:, None] / rate_hz
        w = dur / dur.sum(axis=0, keepdims=True)
        dur_mean = (w * d_s).sum(axis=0)
        dur_std = np.maximum(np.sqrt((w * (d_s - dur_mean) ** 2).sum(axis=0)), opts.min_duration_std_s)
        params = HsmmParams(_row_normalise(init[None], opts.init_prior, False)[0],
                            _row_normalise(trans, opts.transition_prior, True), means, covs, dur_mean, dur_std)
    return params, history


def _expectations(params: HsmmParams, x: NDArray[np.float64], rate_hz: float):  # type: ignore[no-untyped-def]
    """E-step of one sequence: (loglik, occupancy (T,K), transitions (K,K), init (K,), durations (D,K))."""
    table = params.duration_table(rate_hz)
    log_b = params.log_emission(x)
    fw = forward(params, log_b, table)
    log_bstar, log_bend = backward(params, log_b, table)
    ll = fw.log_likelihood
    n_t, k = log_b.shape
    start_post = np.exp(fw.log_start + log_bstar - ll)
    end_post = np.exp(fw.log_end + log_bend - ll)
    end_post[-1] = 0.0  # the last segment is censored, it does not end inside the sequence
    gamma = np.cumsum(start_post, axis=0) - np.vstack([np.zeros((1, k)), np.cumsum(end_post, axis=0)[:-1]])
    gamma = np.clip(gamma, 0.0, 1.0)
    with np.errstate(divide="ignore"):
        log_t = np.log(params.transition)
    xi = np.exp(logsumexp(fw.log_end[:-1, :, None] + log_t[None] + log_bstar[1:, None, :], axis=0) - ll)
    cum = np.vstack([np.zeros((1, k)), np.cumsum(log_b, axis=0)])
    dur = np.zeros((table.max_steps, k))
    for t in range(n_t):
        n = min(table.max_steps, t + 1)
        starts = t + 1 - np.arange(1, n + 1)
        tail = table.log_pmf[:n] + log_bend[t] if t < n_t - 1 else table.log_survival[:n]
        dur[:n] += np.exp(fw.log_start[starts] + cum[t + 1] - cum[starts] + tail - ll)
    return ll, gamma, xi, start_post[0], dur

