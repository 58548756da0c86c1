"""GMR conditioning: hand-computed 2-D cases, the standard sign, mixing by weights."""

from __future__ import annotations

import numpy as np

from shared.learning import GmrRegressor


def test_two_dimensional_case_by_hand() -> None:
    # mu = (1, 2), S = [[2, 1], [1, 3]]: E[y | x] = 2 + (1/2)(x - 1); at x = 3 -> 3.
    gmr = GmrRegressor.from_joint(np.array([[1.0, 2.0]]), np.array([[[2.0, 1.0], [1.0, 3.0]]]), np.array([0]), np.array([1]))
    assert gmr.predict(np.array([3.0]), np.array([1.0]))[0] == 3.0
    assert gmr.predict(np.array([-1.0]), np.array([1.0]))[0] == 1.0  # the paper's sign would give 3


def test_weights_mix_the_per_state_conditionals() -> None:
    means = np.array([[0.0, 0.0], [4.0, 10.0]])
    covs = np.array([[[1.0, 0.5], [0.5, 1.0]], [[2.0, -1.0], [-1.0, 2.0]]])
    gmr = GmrRegressor.from_joint(means, covs, np.array([0]), np.array([1]))
    x = np.array([2.0])
    first, second = 0.5 * 2.0, 10.0 - 0.5 * (2.0 - 4.0)
    assert np.isclose(gmr.predict(x, np.array([0.25, 0.75]))[0], 0.25 * first + 0.75 * second)


def test_multivariate_gain_matches_direct_formula() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5, 5))
    cov = a @ a.T + np.eye(5)
    mean = rng.normal(size=5)
    gmr = GmrRegressor.from_joint(mean[None], cov[None], np.arange(3), np.arange(3, 5))
    x = rng.normal(size=3)
    direct = mean[3:] + cov[3:, :3] @ np.linalg.inv(cov[:3, :3]) @ (x - mean[:3])
    np.testing.assert_allclose(gmr.predict(x, np.array([1.0])), direct)
