"""The fused readout equals the step-by-step formulas it folds together, on recorded handovers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shared.data import load_dataset, resample
from shared.learning import GmrRegressor, OnlineFeatures, OnlineForward, load_model
from shared.learning.readout import AffineReadout

ROOT = Path(__file__).resolve().parents[2]


def test_readout_equals_normalise_emission_gmr_denormalise() -> None:
    model = load_model(ROOT / "models" / "hsmm" / "default.npz")
    demos, _ = load_dataset(ROOT / "data" / "demos", pairs=("P11_P12",))
    features = OnlineFeatures(model.layout, model.rate_hz, model.dist_ref_m)
    demo = resample(demos[0], model.rate_hz)
    raw = np.array([features.step(demo.receiver_left[t], demo.receiver_right[t], demo.giver_left[t],
                                  demo.giver_right[t], demo.object[t]) for t in range(len(demo))])
    raw = np.vstack([raw, raw[:5] + 3.0])  # and a few far outside the training data
    marginal = model.hsmm.marginal(model.input_dims)
    readout = OnlineForward(marginal, model.rate_hz, AffineReadout.from_model(model)).readout
    gmr = GmrRegressor.from_joint(model.hsmm.means, model.hsmm.covs, model.input_dims, model.output_dims)
    rng = np.random.default_rng(0)
    for x in raw:
        z = model.normaliser.apply(x, model.input_dims)
        log_b, per_state = readout(x)
        want = marginal.log_emission(z)
        np.testing.assert_allclose(log_b, want, rtol=1e-12, atol=1e-9)
        h = rng.dirichlet(np.ones(model.hsmm.n_states))
        np.testing.assert_allclose(h @ per_state, model.normaliser.invert(gmr.predict(z, h), model.output_dims),
                                   rtol=0, atol=1e-12)
