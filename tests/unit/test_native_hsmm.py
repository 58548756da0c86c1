"""The compiled HSMM step refuses malformed tables and inputs with a clear error, and an
observation no state can explain restarts it from the prior (it never returns NaN)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from handover_native import OnlineHsmm

from shared.learning import HsmmParams, OnlineForward, forward

PMF = [[0.5, 0.25], [0.5, 0.75]]
SURVIVAL = [[1.0, 1.0], [0.5, 0.75]]
TRANSITION = [[0.0, 1.0], [1.0, 0.0]]
INIT = [0.5, 0.5]


def _params() -> HsmmParams:
    rng = np.random.default_rng(3)
    means = rng.normal(size=(2, 3))
    return HsmmParams(np.array(INIT), np.array(TRANSITION), means, np.stack([np.eye(3)] * 2),
                      np.array([0.2, 0.3]), np.array([0.05, 0.1]))


@pytest.mark.parametrize(("pmf", "survival", "transition", "init", "message"), [
    ([[0.5, 0.5]], [[1.0, 1.0]], TRANSITION, INIT, "D >= 2"),
    (PMF, SURVIVAL, [[0.0, 1.0]], INIT, "transition rows"),
    ([[0.5], [0.5]], SURVIVAL, TRANSITION, INIT, "pmf: every row must have 2 values"),
    (PMF, SURVIVAL, TRANSITION, [0.5, math.nan], "init must be finite"),
    (PMF, [[1.0, math.inf], [0.5, 0.75]], TRANSITION, INIT, "survival must be finite"),
    (PMF, SURVIVAL, [[0.0, 1.0], [-1.0, 0.0]], INIT, "transition must not be negative"),
])
def test_malformed_tables_are_refused(pmf, survival, transition, init, message) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError, match=message):
        OnlineHsmm(pmf, survival, transition, init)


def test_malformed_readout_and_inputs_are_refused() -> None:
    with pytest.raises(ValueError, match="readout weights"):
        OnlineHsmm(PMF, SURVIVAL, TRANSITION, INIT, ([[1.0]] * 5, [0.0] * 5, [0.0, 0.0], 1))
    with pytest.raises(ValueError, match="readout offsets must have 4"):
        OnlineHsmm(PMF, SURVIVAL, TRANSITION, INIT, ([[1.0]] * 4, [0.0] * 3, [0.0, 0.0], 1))
    core = OnlineHsmm(PMF, SURVIVAL, TRANSITION, INIT)
    with pytest.raises(ValueError, match="log_b must have 2 values, got 3"):
        core.step([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="built without a readout"):
        core.step_features([0.0])
    with_readout = OnlineHsmm(PMF, SURVIVAL, TRANSITION, INIT, ([[1.0]] * 4, [0.0] * 4, [0.0, 0.0], 1))
    with pytest.raises(ValueError, match="features must have 1 values, got 2"):
        with_readout.step_features([0.0, 1.0])


@pytest.mark.parametrize("impossible", [[math.nan, 0.0], [0.0, math.nan], [math.inf, 0.0], [-math.inf, -math.inf]])
def test_an_observation_no_state_explains_restarts_from_the_prior(impossible: list[float]) -> None:
    params, rate = _params(), 20.0
    online = OnlineForward(params, rate)
    log_b = params.log_emission(params.sample(np.random.default_rng(5), 30, rate)[0])
    for lb in log_b[:10]:
        online.step(lb)
    assert online.log_likelihood < 0.0
    np.testing.assert_array_equal(online.step(np.array(impossible)), params.init)
    assert online.log_likelihood == 0.0
    after = np.array([online.step(lb) for lb in log_b[10:]])  # and it goes on as if started there
    np.testing.assert_allclose(after, forward(params, log_b[10:], params.duration_table(rate)).state_probabilities,
                               atol=1e-10)


def test_weights_far_below_the_best_hypothesis_stay_exact() -> None:
    """Emissions that differ by more than a float64 spans push the losing states' weights
    under the normal range, where they are set to zero: h still equals the log-space batch."""
    params, rate = _params(), 20.0
    log_b = params.log_emission(params.sample(np.random.default_rng(8), 200, rate)[0])
    log_b[::7, 0] -= 800.0
    online = OnlineForward(params, rate)
    h = np.array([online.step(lb) for lb in log_b])
    batch = forward(params, log_b, params.duration_table(rate))
    np.testing.assert_allclose(h, batch.state_probabilities, atol=1e-10)
    assert online.log_likelihood == pytest.approx(batch.log_likelihood, rel=1e-10)
