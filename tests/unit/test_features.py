"""Features: online == batch, exact derivatives, layout sizes, output integration."""

from __future__ import annotations

import numpy as np
import pytest

from shared.data import Demonstration
from shared.learning import FeatureLayout, OnlineFeatures, input_features, output_features
from shared.learning.features import causal_velocity, mid_transfer_distances


def _demo(n: int = 90, rate_hz: float = 30.0, seed: int = 0) -> Demonstration:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate_hz
    walk = lambda: np.cumsum(rng.normal(0.0, 0.01, (n, 3)), axis=0) + rng.normal(0.0, 0.5, 3)  # noqa: E731
    phase = np.repeat([0, 1, 2], [n // 3, n // 3, n - 2 * (n // 3)])
    return Demonstration("d#1", "P07", "P08", "pot", t, walk(), walk(), walk(), walk(), walk(), phase, rate_hz)


def test_default_layout_is_15_inputs() -> None:
    layout = FeatureLayout()
    assert layout.input_dim == 15 and layout.to_dict()["output_dim"] == 6
    assert FeatureLayout(("receiver_pos", "distances")).input_dim == 9
    with pytest.raises(ValueError, match="input blocks"):
        FeatureLayout(("receiver_pos", "nonsense"))


@pytest.mark.parametrize("inputs", [("receiver_pos", "receiver_vel", "distances"), ("distances", "giver_pos", "receiver_vel")])
def test_online_features_equal_batch(inputs: tuple[str, ...]) -> None:
    demo, layout = _demo(), FeatureLayout(inputs)
    ref = np.array([0.1, 0.05, 0.07])
    batch = input_features(demo, layout, ref)
    online = OnlineFeatures(layout, demo.rate_hz, ref)
    steps = np.array([online.step(demo.receiver_left[t], demo.receiver_right[t], demo.giver_left[t],
                                  demo.giver_right[t], demo.object[t]) for t in range(len(demo))])
    np.testing.assert_allclose(steps, batch, atol=1e-12)
    online.reset()
    first = online.step(demo.receiver_left[0], demo.receiver_right[0], demo.giver_left[0], demo.giver_right[0], demo.object[0])
    np.testing.assert_allclose(first, batch[0], atol=1e-12)


def test_causal_velocity_is_exact_on_quadratics_in_m_per_s() -> None:
    rate = 50.0
    t = np.arange(100) / rate
    x = (0.3 * t**2 - 0.2 * t + 1.0)[:, None]
    v = causal_velocity(x, rate, window=7)
    np.testing.assert_allclose(v[6:, 0], 0.6 * t[6:] - 0.2, atol=1e-9)


def test_output_velocities_integrate_back_to_the_trajectory() -> None:
    demo = _demo()
    v = output_features(demo, smooth_s=0.0)
    pos = demo.giver_left[0] + np.vstack([np.zeros(3), np.cumsum(v[:-1, :3], axis=0)]) / demo.rate_hz
    np.testing.assert_allclose(pos, demo.giver_left, atol=1e-9)


def test_mid_transfer_distance_reference() -> None:
    demo = _demo()
    i = 45  # middle of the transfer frames 30..59
    g = 0.5 * (demo.giver_left[i] + demo.giver_right[i])
    r = 0.5 * (demo.receiver_left[i] + demo.receiver_right[i])
    expected = [np.linalg.norm(g - r), np.linalg.norm(demo.object[i] - g), np.linalg.norm(demo.object[i] - r)]
    np.testing.assert_allclose(mid_transfer_distances(demo), expected)
    features = input_features(demo, FeatureLayout(), mid_transfer_distances(demo))
    np.testing.assert_allclose(features[i, 12:], 0.0, atol=1e-12)
