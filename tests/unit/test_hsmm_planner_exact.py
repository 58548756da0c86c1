"""The HSMM planner's step equals a textbook computation of the same plan on recorded handovers.

The step is written for speed (in-place windows, plain floats on 3-vectors, model constants
computed once); this pins it, to 1e-9, to the formulas it implements, each written the
obvious way: features from the receiver's recent samples, scipy's Gaussian densities, the
batch forward over everything seen so far, GMR from the covariance blocks, the transfer
coupling and the speed clamp, integrated from the plan pulled back within the lead bound.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from shared.data import load_dataset, resample
from shared.learning import forward, load_model
from shared.learning.features import causal_derivative_coefficients
from shared.planning import HsmmPlanner, PlannerInput

ROOT = Path(__file__).resolve().parents[2]
STEPS = 100
COUPLING_S = 0.15
MAX_SPEED_MPS = 0.8


@pytest.fixture(scope="module")
def model():  # type: ignore[no-untyped-def]
    return load_model(ROOT / "models" / "hsmm" / "default.npz")


def _observations(model) -> list[PlannerInput]:  # type: ignore[no-untyped-def]
    """Held-out handovers back to back with noisy robot hands (the lead bound acts), the
    contact distance known for a while, and the object released near each one's end."""
    demos, _ = load_dataset(ROOT / "data" / "demos", pairs=("P09_P10",))
    rng = np.random.default_rng(3)
    frames = []
    for demo in (resample(d, model.rate_hz) for d in demos):
        frames += [PlannerInput(len(frames) / model.rate_hz, demo.receiver_left[t], demo.receiver_right[t],
                                demo.giver_left[t] + rng.normal(0.0, 0.03, 3), demo.giver_right[t] + rng.normal(0.0, 0.03, 3),
                                demo.object[t], robot_holds=t < len(demo) - 15, contact_x_m=0.12 if 20 <= t < 50 else None)
                   for t in range(len(demo))]
    assert len(frames) >= STEPS
    return frames[:STEPS]


class _Reference:
    """The planner's arithmetic written out plainly (default limits, finite inputs)."""

    def __init__(self, model) -> None:  # type: ignore[no-untyped-def]
        self.model = model
        self.dims_in, self.dims_out = model.input_dims, model.output_dims
        self.marginal = model.hsmm.marginal(self.dims_in)
        self.coef = causal_derivative_coefficients(model.layout.window_samples(model.rate_hz))
        self.shift = model.holding_offset_m
        self.receiver: list[np.ndarray] = []
        self.log_b: list[np.ndarray] = []
        self.plan: tuple[np.ndarray, np.ndarray] | None = None

    def _features(self, rl, rr, left, right, obj) -> np.ndarray:  # type: ignore[no-untyped-def]
        self.receiver.append(np.concatenate([rl, rr]))
        w = len(self.coef)
        recent = [self.receiver[max(len(self.receiver) - 1 - k, 0)] for k in range(w)]  # newest first, first sample repeated
        vel = sum(c * r for c, r in zip(self.coef, recent)) * self.model.rate_hz
        giver_mid, receiver_mid = 0.5 * (left + right), 0.5 * (rl + rr)
        dist = np.array([np.linalg.norm(giver_mid - receiver_mid), np.linalg.norm(obj - giver_mid),
                         np.linalg.norm(obj - receiver_mid)]) - self.model.dist_ref_m
        return np.concatenate([rl, rr, vel, dist])

    def _gmr(self, z: np.ndarray, h: np.ndarray) -> np.ndarray:
        hsmm, i, o = self.model.hsmm, self.dims_in, self.dims_out
        per_state = [m[o] + c[np.ix_(o, i)] @ np.linalg.solve(c[np.ix_(i, i)], z - m[i]) for m, c in zip(hsmm.means, hsmm.covs)]
        return h @ np.array(per_state)

    def step(self, obs: PlannerInput) -> tuple[np.ndarray, ...]:
        if self.plan is None:
            left, right = obs.robot_left, obs.robot_right
        else:
            left, right = (p if np.linalg.norm(p - m) <= 0.05 else m + (p - m) * 0.05 / np.linalg.norm(p - m)
                           for p, m in zip(self.plan, (obs.robot_left, obs.robot_right)))
        norm = self.model.normaliser
        x = self._features(obs.receiver_left, obs.receiver_right, left - self.shift, right - self.shift, obs.object)
        z = (x - norm.mean[self.dims_in]) / norm.std[self.dims_in]
        self.log_b.append([multivariate_normal(m, c).logpdf(z) for m, c in zip(self.marginal.means, self.marginal.covs)])
        log_b = np.array(self.log_b)
        h = forward(self.marginal, log_b, self.marginal.duration_table(self.model.rate_hz)).state_probabilities[-1]
        v = self._gmr(z, h) * norm.std[self.dims_out] + norm.mean[self.dims_out]
        phase = self.model.phase_probabilities(h)
        if obs.robot_holds:
            offset = self.model.transfer_offset_m - np.concatenate([self.shift, self.shift])
            if obs.contact_x_m is not None:
                offset[[0, 3]] = obs.contact_x_m
            target = np.concatenate([obs.receiver_right, obs.receiver_left]) - offset
            v = v + phase[1] * (target - np.concatenate([left, right])) / COUPLING_S
        v_left, v_right = (u * min(1.0, MAX_SPEED_MPS / np.linalg.norm(u)) for u in (v[:3], v[3:]))
        self.plan = (left + v_left / self.model.rate_hz, right + v_right / self.model.rate_hz)
        return (*self.plan, v_left, v_right, phase)


def test_planner_step_equals_the_textbook_plan_to_1e9(model) -> None:  # type: ignore[no-untyped-def]
    planner = HsmmPlanner(model, max_speed_mps=MAX_SPEED_MPS, transfer_coupling_s=COUPLING_S, tcp_hands=True)
    reference = _Reference(model)
    phases = []
    for obs in _observations(model):
        got, want = planner.step(obs), reference.step(obs)
        for name, a, b in zip(("left", "right", "velocity_left", "velocity_right", "phase"),
                              (got.left, got.right, got.velocity_left, got.velocity_right, got.phase), want):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9, err_msg=f"{name} at t={obs.time_s:.3f} s")
        phases.append(got.phase)
    assert len(reference.log_b) > 5 * planner._forward.table.max_steps  # the duration window wraps: not vacuous
    assert {int(np.argmax(p)) for p in phases} >= {0, 1}  # reach and transfer both seen: the coupling acts
