"""The shipped model's online HSMM step equals the batch reference on recorded handovers.

The online step is written for speed (scaled probabilities instead of logs, stacked tables,
a whole-window step); this pins it to the batch log-space ``forward`` and to textbook
formulas on the real model (12 states, D = 16 duration steps at 30 Hz, 15-D input), over a
stream far longer than D.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from shared.data import load_dataset, resample
from shared.learning import OnlineFeatures, OnlineForward, forward, load_model

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def stream() -> tuple[object, np.ndarray]:
    """Normalised input features of held-out handovers played back to back."""
    model = load_model(ROOT / "models" / "hsmm" / "default.npz")
    demos, _ = load_dataset(ROOT / "data" / "demos", pairs=("P09_P10", "P11_P12"))
    features = OnlineFeatures(model.layout, model.rate_hz, model.dist_ref_m)
    rows = []
    for demo in (resample(d, model.rate_hz) for d in demos):
        for t in range(len(demo)):
            rows.append(features.step(demo.receiver_left[t], demo.receiver_right[t], demo.giver_left[t],
                                      demo.giver_right[t], demo.object[t]))
    return model, model.normaliser.apply(np.array(rows), model.input_dims)


def test_emission_matches_scipy_gaussian(stream: tuple[object, np.ndarray]) -> None:
    model, z = stream
    marginal = model.hsmm.marginal(model.input_dims)  # type: ignore[attr-defined]
    got = marginal.log_emission(z[:200])
    want = np.stack([multivariate_normal(m, c).logpdf(z[:200]) for m, c in zip(marginal.means, marginal.covs)], axis=1)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(marginal.log_emission(z[7]), want[7], rtol=1e-9, atol=1e-9)  # one observation too


def test_online_step_equals_batch_forward_to_1e9(stream: tuple[object, np.ndarray]) -> None:
    model, z = stream
    marginal = model.hsmm.marginal(model.input_dims)  # type: ignore[attr-defined]
    log_b = marginal.log_emission(z)
    table = marginal.duration_table(model.rate_hz)  # type: ignore[attr-defined]
    assert len(log_b) > 10 * table.max_steps  # the window wraps many times
    online = OnlineForward(marginal, model.rate_hz)  # type: ignore[attr-defined]
    h = np.array([online.step(lb) for lb in log_b])
    batch = forward(marginal, log_b, table)
    np.testing.assert_allclose(h, batch.state_probabilities, atol=1e-9)
    assert online.log_likelihood == pytest.approx(batch.log_likelihood, rel=1e-9)
    assert len(np.unique(h.argmax(axis=1))) == model.hsmm.n_states  # every state is visited: not vacuous  # type: ignore[attr-defined]


def test_online_step_equals_batch_forward_through_tracking_glitches(stream: tuple[object, np.ndarray]) -> None:
    """Frames metres off (a marker swap, a reflection) make every state hundreds of orders of
    magnitude less likely than the best one; the online step scales them away and keeps the
    batch recursion's answer, before, during and after the glitch."""
    model, z = stream
    marginal = model.hsmm.marginal(model.input_dims)  # type: ignore[attr-defined]
    glitched = z.copy()
    rng = np.random.default_rng(4)
    frames = rng.choice(len(z), size=len(z) // 20, replace=False)
    glitched[frames] += rng.normal(0.0, 30.0, (len(frames), z.shape[1]))  # ~30 std off in every feature
    log_b = marginal.log_emission(glitched)
    assert np.median(np.ptp(log_b[frames], axis=1)) > 750  # states disagree by more than a float64 ratio spans
    online = OnlineForward(marginal, model.rate_hz)  # type: ignore[attr-defined]
    h = np.array([online.step(lb) for lb in log_b])
    batch = forward(marginal, log_b, marginal.duration_table(model.rate_hz))  # type: ignore[attr-defined]
    np.testing.assert_allclose(h, batch.state_probabilities, atol=1e-9)
    assert online.log_likelihood == pytest.approx(batch.log_likelihood, rel=1e-9)
