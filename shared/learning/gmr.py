"""Gaussian mixture regression: giver velocities from the receiver's features.

Per state i, the conditional mean of the output given the input is
mu2_i + S21_i S11_i^-1 (y1 - mu1_i) (the standard sign; the paper's Eq. 5 writes
mu1 - y1). The prediction mixes them with the HSMM's filtered state probabilities h_i.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.errors import ModelError


@dataclass(frozen=True)
class GmrRegressor:
    """Per-state affine maps out = mean_out + gain @ (x - mean_in), precomputed once."""

    means_in: NDArray[np.float64]
    means_out: NDArray[np.float64]
    gains: NDArray[np.float64]

    def __post_init__(self) -> None:
        k, d_in = self.means_in.shape
        if self.means_out.shape[0] != k or self.gains.shape != (k, self.means_out.shape[1], d_in):
            raise ModelError("GMR shapes disagree: means_in (K,Din), means_out (K,Dout), gains (K,Dout,Din)")

    @classmethod
    def from_joint(cls, means: NDArray[np.float64], covs: NDArray[np.float64],
                   in_dims: NDArray[np.int64], out_dims: NDArray[np.int64]) -> GmrRegressor:
        """Condition joint Gaussians (K, D) / (K, D, D) on the ``in_dims`` block."""
        s11 = covs[:, in_dims][:, :, in_dims]
        s21 = covs[:, out_dims][:, :, in_dims]
        gains = np.linalg.solve(s11, s21.transpose(0, 2, 1)).transpose(0, 2, 1)  # S21 S11^-1 (S11 symmetric)
        return cls(means[:, in_dims], means[:, out_dims], gains)

    def predict(self, x_in: NDArray[np.float64], weights: NDArray[np.float64]) -> NDArray[np.float64]:
        """Mixture of conditional means for one input (Din,) with state weights (K,)."""
        per_state = self.means_out + np.matmul(self.gains, (x_in - self.means_in)[:, :, None])[:, :, 0]
        return weights @ per_state
