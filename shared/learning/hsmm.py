"""Hidden semi-Markov model parameters: Gaussian emissions, Gaussian durations in seconds.

Durations are stored in seconds and turned into a step table only when a rate is given,
so a model trained at one rate runs at another. Self-transitions are zero: staying in a
state is what the duration distribution describes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.special import logsumexp

from shared.errors import ModelError

_LOG_2PI = float(np.log(2.0 * np.pi))


@dataclass(frozen=True)
class DurationTable:
    """Per-step duration distribution at one rate: rows are d = 1..D, columns states."""

    log_pmf: NDArray[np.float64]
    log_survival: NDArray[np.float64]

    @property
    def max_steps(self) -> int:
        return int(self.log_pmf.shape[0])


@dataclass(frozen=True)
class HsmmParams:
    """K-state HSMM over D-dimensional observations (normalised feature space)."""

    init: NDArray[np.float64]
    transition: NDArray[np.float64]
    means: NDArray[np.float64]
    covs: NDArray[np.float64]
    duration_mean_s: NDArray[np.float64]
    duration_std_s: NDArray[np.float64]

    def __post_init__(self) -> None:
        k, d = np.shape(self.means) if np.ndim(self.means) == 2 else (0, 0)
        shapes = {"init": (k,), "transition": (k, k), "covs": (k, d, d), "duration_mean_s": (k,), "duration_std_s": (k,)}
        for name, shape in shapes.items():
            arr = np.asarray(getattr(self, name), dtype=float)
            if k == 0 or arr.shape != shape or not np.all(np.isfinite(arr)):
                raise ModelError(f"HSMM {name} must be finite with shape {shape}, got {arr.shape}")
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "means", np.asarray(self.means, dtype=float))
        if not np.isclose(self.init.sum(), 1.0) or np.any(self.init < 0):
            raise ModelError("HSMM init must be a probability vector")
        if np.any(self.transition < 0) or not np.allclose(self.transition.sum(axis=1), 1.0) or (k > 1 and np.any(np.diag(self.transition) > 0)):
            raise ModelError("HSMM transition rows must be probability vectors with a zero diagonal")
        if np.any(self.duration_mean_s <= 0) or np.any(self.duration_std_s <= 0):
            raise ModelError("HSMM durations must have positive mean and std (seconds)")
        try:
            chol = np.linalg.cholesky(self.covs)
        except np.linalg.LinAlgError as exc:
            raise ModelError("HSMM covariances must be positive definite") from exc
        object.__setattr__(self, "_chol", chol)
        object.__setattr__(self, "_chol_inv", np.linalg.inv(chol))
        object.__setattr__(self, "_log_norm", -np.log(np.diagonal(chol, axis1=-2, axis2=-1)).sum(axis=-1) - 0.5 * d * _LOG_2PI)

    @property
    def whitening(self) -> NDArray[np.float64]:
        """(K, D, D) inverse Cholesky factors L_k^-1: |L_k^-1 (x - mu_k)|^2 is the Mahalanobis
        distance in :meth:`log_emission`."""
        chol_inv: NDArray[np.float64] = self._chol_inv  # type: ignore[attr-defined]
        return chol_inv

    @property
    def log_normaliser(self) -> NDArray[np.float64]:
        """(K,) each state's Gaussian log-density at its mean."""
        log_norm: NDArray[np.float64] = self._log_norm  # type: ignore[attr-defined]
        return log_norm

    @property
    def n_states(self) -> int:
        return int(self.means.shape[0])

    @property
    def dim(self) -> int:
        return int(self.means.shape[1])

    def marginal(self, dims: NDArray[np.int64] | slice) -> HsmmParams:
        """The same HSMM over a subset of dimensions (e.g. the inputs for conditioning)."""
        idx = np.arange(self.dim)[dims]
        return HsmmParams(self.init, self.transition, self.means[:, idx], self.covs[:, idx][:, :, idx],
                          self.duration_mean_s, self.duration_std_s)

    def duration_table(self, rate_hz: float, span_std: float = 4.0) -> DurationTable:
        """Discretised durations at ``rate_hz``: Gaussian density at d/rate, normalised over
        d = 1..D with D covering every state's mean + ``span_std`` std."""
        if not rate_hz > 0:
            raise ModelError("rate_hz must be positive")
        max_steps = max(2, int(np.ceil(np.max(self.duration_mean_s + span_std * self.duration_std_s) * rate_hz)))
        d_s = np.arange(1, max_steps + 1)[:, None] / rate_hz
        log_dens = -0.5 * ((d_s - self.duration_mean_s) / self.duration_std_s) ** 2
        log_pmf = log_dens - logsumexp(log_dens, axis=0)
        with np.errstate(divide="ignore"):
            log_surv = np.log(np.clip(np.cumsum(np.exp(log_pmf)[::-1], axis=0)[::-1], 0.0, 1.0))
        return DurationTable(log_pmf, log_surv)

    def log_emission(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Gaussian log-densities of (..., D) observations under each state: (..., K)."""
        diff = np.asarray(x, dtype=float)[..., None, :] - self.means
        sol = np.matmul(self.whitening, diff[..., None])  # (..., K, D, 1); matmul is ~2x einsum's speed per step
        return -0.5 * np.square(sol).sum(axis=(-2, -1)) + self.log_normaliser

    def sample(self, rng: np.random.Generator, n_steps: int, rate_hz: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """Draw (observations (n, D), states (n,)) by sampling state, duration, emissions."""
        table = self.duration_table(rate_hz)
        pmf = np.exp(table.log_pmf)
        states = np.empty(n_steps, dtype=np.int64)
        t, state = 0, int(rng.choice(self.n_states, p=self.init))
        while t < n_steps:
            d = 1 + int(rng.choice(table.max_steps, p=pmf[:, state] / pmf[:, state].sum()))
            states[t : t + d] = state
            t += d
            state = int(rng.choice(self.n_states, p=self.transition[state]))
        chol: NDArray[np.float64] = self._chol  # type: ignore[attr-defined]
        noise = rng.standard_normal((n_steps, self.dim))
        obs = self.means[states] + np.einsum("tij,tj->ti", chol[states], noise)
        return obs, states
