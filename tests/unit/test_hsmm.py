"""HSMM forward against brute force and a slow direct recursion; online == batch; EM; sampling."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from shared.errors import ModelError
from shared.learning import HsmmParams, OnlineForward, backward, forward
from shared.learning.fitting import FitOptions, fit_em, fit_supervised


def _model(k: int = 3, dim: int = 2, seed: int = 0, rate_hz: float = 10.0) -> HsmmParams:
    rng = np.random.default_rng(seed)
    trans = rng.uniform(0.1, 1.0, (k, k))
    np.fill_diagonal(trans, 0.0)
    return HsmmParams(
        init=np.full(k, 1.0 / k), transition=trans / trans.sum(axis=1, keepdims=True),
        means=rng.normal(0.0, 1.5, (k, dim)), covs=np.stack([np.eye(dim) * rng.uniform(0.5, 1.5) for _ in range(k)]),
        duration_mean_s=rng.uniform(0.15, 0.3, k), duration_std_s=rng.uniform(0.05, 0.1, k),
    )


def _compositions(total: int, max_part: int):  # type: ignore[no-untyped-def]
    if total == 0:
        yield ()
        return
    for first in range(1, min(max_part, total) + 1):
        for rest in _compositions(total - first, max_part):
            yield (first, *rest)


def _brute_force(params: HsmmParams, log_b: np.ndarray, rate_hz: float) -> tuple[float, np.ndarray]:
    """Sum over every segmentation and state sequence: P(y_1..T) and P(state at T, y_1..T).
    The last segment is censored: it has lasted *at least* its observed length."""
    table = params.duration_table(rate_hz)
    pmf, surv = np.exp(table.log_pmf), np.exp(table.log_survival)
    b = np.exp(log_b)
    n_t, k = b.shape
    joint_last = np.zeros(k)
    for parts in _compositions(n_t, table.max_steps):
        for states in itertools.product(range(k), repeat=len(parts)):
            if any(a == c for a, c in zip(states, states[1:])):
                continue
            p, t = params.init[states[0]], 0
            for n, (state, d) in enumerate(zip(states, parts)):
                if n > 0:
                    p *= params.transition[states[n - 1], state]
                p *= (surv if n == len(parts) - 1 else pmf)[d - 1, state] * np.prod(b[t : t + d, state])
                t += d
            joint_last[states[-1]] += p
    return float(np.log(joint_last.sum())), joint_last / joint_last.sum()


def _slow_recursion(params: HsmmParams, log_b: np.ndarray, rate_hz: float) -> np.ndarray:
    """The explicit-duration recursion written out in probability space, no tricks."""
    table = params.duration_table(rate_hz)
    pmf, surv, b = np.exp(table.log_pmf), np.exp(table.log_survival), np.exp(log_b)
    n_t, k = b.shape
    start, end, occ = np.zeros((n_t, k)), np.zeros((n_t, k)), np.zeros((n_t, k))
    for t in range(n_t):
        for j in range(k):
            start[t, j] = params.init[j] if t == 0 else sum(end[t - 1, i] * params.transition[i, j] for i in range(k))
        for j in range(k):
            for d in range(1, min(table.max_steps, t + 1) + 1):
                emit = np.prod(b[t - d + 1 : t + 1, j])
                end[t, j] += start[t - d + 1, j] * pmf[d - 1, j] * emit
                occ[t, j] += start[t - d + 1, j] * surv[d - 1, j] * emit
    return occ


@pytest.mark.parametrize("k,n_t,seed", [(2, 9, 0), (3, 8, 1)])
def test_forward_matches_brute_force(k: int, n_t: int, seed: int) -> None:
    params, rate = _model(k, seed=seed), 10.0
    assert params.duration_table(rate).max_steps <= 8  # D < T, so truncation is exercised
    x = np.random.default_rng(seed).normal(0.0, 1.5, (n_t, 2))
    log_b = params.log_emission(x)
    log_lik, last_state = _brute_force(params, log_b, rate)
    fw = forward(params, log_b, params.duration_table(rate))
    assert fw.log_likelihood == pytest.approx(log_lik, rel=1e-10)
    np.testing.assert_allclose(fw.state_probabilities[-1], last_state, atol=1e-12)


def test_forward_matches_slow_recursion_and_online_matches_batch() -> None:
    params, rate = _model(3, seed=4), 20.0
    x = params.sample(np.random.default_rng(4), 20, rate)[0]
    log_b = params.log_emission(x)
    fw = forward(params, log_b, params.duration_table(rate))
    slow = _slow_recursion(params, log_b, rate)
    np.testing.assert_allclose(fw.state_probabilities, slow / slow.sum(axis=1, keepdims=True), atol=1e-10)
    online = OnlineForward(params, rate)
    h = np.array([online.step(lb) for lb in log_b])
    np.testing.assert_allclose(h, fw.state_probabilities, atol=1e-10)
    assert online.log_likelihood == pytest.approx(fw.log_likelihood, rel=1e-10)


def test_online_stays_exact_and_bounded_on_long_sequences() -> None:
    params, rate = _model(3, seed=6), 20.0
    x = params.sample(np.random.default_rng(6), 600, rate)[0]
    log_b = params.log_emission(x)
    online = OnlineForward(params, rate)
    size = online.state_bytes
    h = np.array([online.step(lb) for lb in log_b])
    assert online.state_bytes == size
    fw = forward(params, log_b, params.duration_table(rate))
    np.testing.assert_allclose(h, fw.state_probabilities, atol=1e-8)
    assert np.all(np.isfinite(h)) and np.allclose(h.sum(axis=1), 1.0)


def test_backward_gives_the_same_likelihood() -> None:
    params, rate = _model(3, seed=7), 20.0
    log_b = params.log_emission(params.sample(np.random.default_rng(7), 40, rate)[0])
    table = params.duration_table(rate)
    log_bstar, _ = backward(params, log_b, table)
    from scipy.special import logsumexp

    assert logsumexp(np.log(params.init) + log_bstar[0]) == pytest.approx(forward(params, log_b, table).log_likelihood, rel=1e-10)


def test_sampling_reproduces_durations_in_seconds_at_any_rate() -> None:
    params = HsmmParams(np.array([1.0, 0.0]), np.array([[0.0, 1.0], [1.0, 0.0]]), np.array([[0.0], [5.0]]),
                        np.ones((2, 1, 1)), np.array([1.0, 0.5]), np.array([0.2, 0.1]))
    for rate in (20.0, 60.0):
        _, states = params.sample(np.random.default_rng(0), 40000, rate)
        change = np.flatnonzero(np.diff(states)) + 1
        bounds = np.concatenate([[0], change])
        lengths = np.diff(np.concatenate([bounds, [len(states)]]))[:-1] / rate
        labels = states[bounds][:-1]
        for k in range(2):
            assert lengths[labels == k].mean() == pytest.approx(params.duration_mean_s[k], rel=0.03)
            assert lengths[labels == k].std() == pytest.approx(params.duration_std_s[k], rel=0.12)


def test_supervised_fit_recovers_model_and_em_increases_likelihood() -> None:
    truth, rate = _model(3, seed=9), 20.0
    truth = HsmmParams(truth.init, truth.transition, truth.means * 2, truth.covs, truth.duration_mean_s, truth.duration_std_s)
    rng = np.random.default_rng(9)
    samples = [truth.sample(rng, 150, rate) for _ in range(8)]
    opts = FitOptions(cov_reg=1e-3)
    fit = fit_supervised([s[0] for s in samples], [s[1] for s in samples], rate, opts)
    np.testing.assert_allclose(fit.means, truth.means, atol=0.15)
    np.testing.assert_allclose(fit.duration_mean_s, truth.duration_mean_s, atol=0.04)
    noisy = HsmmParams(fit.init, fit.transition, fit.means + 0.5, fit.covs * 2, fit.duration_mean_s * 1.5, fit.duration_std_s)
    _, history = fit_em(noisy, [s[0] for s in samples], rate, iterations=4, options=opts)
    assert all(b >= a - 1e-6 * abs(a) for a, b in zip(history, history[1:]))
    assert history[-1] > history[0] + 10


def test_invalid_parameters_are_rejected() -> None:
    good = _model(2)
    with pytest.raises(ModelError, match="zero diagonal"):
        HsmmParams(good.init, np.eye(2), good.means, good.covs, good.duration_mean_s, good.duration_std_s)
    with pytest.raises(ModelError, match="positive definite"):
        HsmmParams(good.init, good.transition, good.means, -good.covs, good.duration_mean_s, good.duration_std_s)
    with pytest.raises(ModelError, match="no data"):
        fit_supervised([np.zeros((10, 2))], [np.zeros(10, dtype=int)], 10.0, FitOptions(n_states=2))
