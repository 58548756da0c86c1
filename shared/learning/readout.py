"""What the online planner reads from one raw feature vector, as one matrix product.

Per HSMM state k the planner needs the Gaussian emission log-density of the normalised
input z = (x - mean_in) / std_in and GMR's conditional mean of the output. Both are
affine in the raw features x, the density up to a square:

    r_k   = L_k^-1 (z - mu_k)                        log b_k(x) = log_norm_k - |r_k|^2 / 2
    out_k = std_out * (mu_out_k + G_k (z - mu_in_k)) + mean_out

with L_k the Cholesky factor of state k's input covariance and G_k its GMR gain
(:class:`~shared.learning.gmr.GmrRegressor`). Stacked, with the normalisation folded in,
the K residual maps and the K output maps are one (K (Din + Dout), Din) matrix.

Why: one planner step reads them once, as one matrix-vector product (in the compiled
step, ``OnlineForward.step_features``) instead of a normalisation, a batched triangular
product, a batched GMR product and a denormalisation. The values are those formulas' to
rounding (~1e-13: the folded constants cancel against the product), not to the last bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.learning.gmr import GmrRegressor
from shared.learning.model import TrainedModel


@dataclass(frozen=True)
class AffineReadout:
    """``weights @ x + offsets`` = every state's residual r_k (Din each), then every state's
    output mean out_k (Dout each); ``log_norm`` the states' density normalisers."""

    weights: NDArray[np.float64]
    offsets: NDArray[np.float64]
    log_norm: NDArray[np.float64]

    @classmethod
    def from_model(cls, model: TrainedModel) -> AffineReadout:
        in_dims, out_dims = model.input_dims, model.output_dims
        marginal = model.hsmm.marginal(in_dims)
        gmr = GmrRegressor.from_joint(model.hsmm.means, model.hsmm.covs, in_dims, out_dims)
        mean_in, std_in = model.normaliser.mean[in_dims], model.normaliser.std[in_dims]
        mean_out, std_out = model.normaliser.mean[out_dims], model.normaliser.std[out_dims]
        whiten = marginal.whitening  # (K, Din, Din) L_k^-1
        shift = mean_in / std_in  # z = x / std_in - shift
        residual_w = whiten / std_in
        residual_b = -np.matmul(whiten, (shift + marginal.means)[:, :, None])[:, :, 0]
        output_w = std_out[:, None] * gmr.gains / std_in
        output_b = std_out * (gmr.means_out - np.matmul(gmr.gains, (shift + gmr.means_in)[:, :, None])[:, :, 0]) + mean_out
        d_in = len(in_dims)
        return cls(np.concatenate([residual_w.reshape(-1, d_in), output_w.reshape(-1, d_in)]),
                   np.concatenate([residual_b.ravel(), output_b.ravel()]), marginal.log_normaliser.copy())

    def as_lists(self) -> tuple[list[list[float]], list[float], list[float], int]:
        """(weights, offsets, log_norm, Dout) as the compiled step takes them."""
        n_states, d_in = len(self.log_norm), self.weights.shape[1]
        d_out = len(self.offsets) // n_states - d_in
        return self.weights.tolist(), self.offsets.tolist(), self.log_norm.tolist(), d_out
