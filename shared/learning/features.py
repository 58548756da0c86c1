"""Feature vectors for the HSMM: what the model sees (input) and what it predicts (output).

Default input (15-D), one reading of the paper's "15-dimensional": receiver left/right
hand positions (6), receiver left/right hand velocities (6) and three distances (3):
giver-hands-centre <-> receiver-hands-centre, object <-> giver-hands-centre,
object <-> receiver-hands-centre, each minus the mean mid-transfer distance learned from
training (the run-time reference the paper leaves implicit). Output (6-D): giver
left/right hand velocities in m/s. Velocities are taken by a causal Savitzky-Golay
differentiator so the online step object reproduces the batch features exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.data.demonstration import Demonstration

BLOCK_DIMS: dict[str, int] = {"receiver_pos": 6, "receiver_vel": 6, "distances": 3, "giver_pos": 6}
"""Input blocks a layout may name, with their sizes."""
OUTPUT_DIM = 6
"""Output block: giver (robot) left then right hand velocity, m/s."""


@dataclass(frozen=True)
class FeatureLayout:
    """Which input blocks, in order; the output is always the giver's hand velocities."""

    inputs: tuple[str, ...] = ("receiver_pos", "receiver_vel", "distances")
    velocity_window_s: float = 0.2

    def __post_init__(self) -> None:
        unknown = [b for b in self.inputs if b not in BLOCK_DIMS]
        if unknown or not self.inputs or len(set(self.inputs)) != len(self.inputs):
            raise ValueError(f"input blocks must be distinct names from {sorted(BLOCK_DIMS)}, got {self.inputs}")
        if not self.velocity_window_s > 0:
            raise ValueError("velocity_window_s must be positive")

    @property
    def input_dim(self) -> int:
        return sum(BLOCK_DIMS[b] for b in self.inputs)

    def window_samples(self, rate_hz: float) -> int:
        """Differentiator window at a given rate (at least 3 samples for a quadratic fit)."""
        return max(3, int(round(self.velocity_window_s * rate_hz)))

    def to_dict(self) -> dict[str, object]:
        return {"inputs": list(self.inputs), "input_dim": self.input_dim, "output": "giver_vel",
                "output_dim": OUTPUT_DIM, "velocity_window_s": self.velocity_window_s}


@dataclass(frozen=True)
class Normaliser:
    """Per-dimension z-score over the joint [input, output] vector, stored with the model."""

    mean: NDArray[np.float64]
    std: NDArray[np.float64]

    def __post_init__(self) -> None:
        if self.mean.shape != self.std.shape or self.mean.ndim != 1 or np.any(self.std <= 0):
            raise ValueError("mean and std must be 1-D of equal length with std > 0")

    @classmethod
    def fit(cls, data: NDArray[np.float64], floor: float = 1e-6) -> Normaliser:
        return cls(data.mean(axis=0), np.maximum(data.std(axis=0), floor))

    def apply(self, x: NDArray[np.float64], dims: slice | NDArray[np.int64] = slice(None)) -> NDArray[np.float64]:
        return (x - self.mean[dims]) / self.std[dims]

    def invert(self, z: NDArray[np.float64], dims: slice | NDArray[np.int64] = slice(None)) -> NDArray[np.float64]:
        return z * self.std[dims] + self.mean[dims]


def causal_derivative_coefficients(window: int) -> NDArray[np.float64]:
    """FIR weights c_k (k = 0 newest) of the slope of a quadratic fitted to the last
    ``window`` samples, evaluated at the newest one: v_t = rate * sum_k c_k x_{t-k}."""
    lags = -np.arange(window, dtype=float)
    vander = np.stack([np.ones(window), lags, lags**2], axis=1)
    return np.linalg.pinv(vander)[1]


def causal_velocity(x: NDArray[np.float64], rate_hz: float, window: int) -> NDArray[np.float64]:
    """Batch causal velocity of (T, n) signals; the start is padded with the first sample,
    exactly as the online differentiator fills its buffer."""
    coef = causal_derivative_coefficients(window)
    padded = np.concatenate([np.repeat(x[:1], window - 1, axis=0), x], axis=0)
    out = np.zeros_like(x, dtype=float)
    for k, c in enumerate(coef):
        out += c * padded[window - 1 - k : window - 1 - k + len(x)]
    return out * rate_hz


def distances(giver_mid: NDArray[np.float64], receiver_mid: NDArray[np.float64],
              obj: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 3): giver<->receiver hand centres, object<->giver, object<->receiver (m)."""
    gaps = np.stack([giver_mid - receiver_mid, obj - giver_mid, obj - receiver_mid], axis=-2)
    return np.sqrt(np.square(gaps).sum(axis=-1))  # what np.linalg.norm computes, at a third of its per-call cost


def mid_transfer_index(demo: Demonstration) -> int:
    """The middle frame of the demonstration's transfer phase: where giver and receiver
    both hold the object, the reference of the distances, the offset and the evaluation."""
    idx = np.flatnonzero(demo.phase == 1)
    return int(idx[len(idx) // 2])


def mid_transfer_distances(demo: Demonstration) -> NDArray[np.float64]:
    """The three distances at the middle frame of the demonstration's transfer phase."""
    i = mid_transfer_index(demo)
    g = 0.5 * (demo.giver_left[i] + demo.giver_right[i])
    r = 0.5 * (demo.receiver_left[i] + demo.receiver_right[i])
    return distances(g, r, demo.object[i])


def facing_receiver_hands(receiver_left: NDArray[np.float64], receiver_right: NDArray[np.float64]) -> NDArray[np.float64]:
    """(..., 6): the receiver hand facing each giver hand, giver left first. Face to face,
    the giver's left hand meets the receiver's right hand and vice versa."""
    return np.concatenate([receiver_right, receiver_left], axis=-1)


def transfer_offset(demo: Demonstration) -> NDArray[np.float64]:
    """(6,) facing receiver hands minus giver hands (left xyz, right xyz) at the middle
    transfer frame: where the object holds the giver's hands relative to the receiver's."""
    i = mid_transfer_index(demo)
    giver = np.concatenate([demo.giver_left[i], demo.giver_right[i]])
    return facing_receiver_hands(demo.receiver_left[i], demo.receiver_right[i]) - giver


def holding_offset(demo: Demonstration) -> NDArray[np.float64]:
    """(3,) the object's centre minus the giver's hand centre, averaged over the frames before
    the transfer: where a person's hand markers sit relative to what they hold (behind it:
    markers are on the back of the hands). A robot's TCPs hold the object at its centre."""
    before = demo.phase == 0
    centre = 0.5 * (demo.giver_left[before] + demo.giver_right[before])
    return np.mean(demo.object[before] - centre, axis=0)


def _blocks(layout: FeatureLayout, receiver_pos: NDArray[np.float64], receiver_vel: NDArray[np.float64],
            giver_pos: NDArray[np.float64], obj: NDArray[np.float64], dist_ref_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Assemble input blocks; positions are (..., 6) = left xyz then right xyz."""
    g_mid = 0.5 * (giver_pos[..., :3] + giver_pos[..., 3:])
    r_mid = 0.5 * (receiver_pos[..., :3] + receiver_pos[..., 3:])
    parts = {"receiver_pos": receiver_pos, "receiver_vel": receiver_vel, "giver_pos": giver_pos,
             "distances": distances(g_mid, r_mid, obj) - dist_ref_m}
    return np.concatenate([parts[b] for b in layout.inputs], axis=-1)


def input_features(demo: Demonstration, layout: FeatureLayout, dist_ref_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """(T, input_dim) features of a demonstration at its own rate (batch version)."""
    receiver = np.concatenate([demo.receiver_left, demo.receiver_right], axis=1)
    giver = np.concatenate([demo.giver_left, demo.giver_right], axis=1)
    vel = causal_velocity(receiver, demo.rate_hz, layout.window_samples(demo.rate_hz))
    return _blocks(layout, receiver, vel, giver, demo.object, dist_ref_m)


def output_features(demo: Demonstration, smooth_s: float = 0.1) -> NDArray[np.float64]:
    """(T, 6) giver hand velocities: forward difference of the smoothed trajectory, so
    that integrating pos += v*dt from the first pose retraces the (smoothed) demonstration;
    ``smooth_s`` = 0 disables the smoothing."""
    giver = np.concatenate([demo.giver_left, demo.giver_right], axis=1)
    window = max(5, int(round(smooth_s * demo.rate_hz)) | 1)
    if smooth_s > 0 and window < len(giver):
        from scipy.signal import savgol_filter  # offline only: scipy.signal costs the hsmm service ~0.5 s at start

        giver = savgol_filter(giver, window, 2, axis=0, mode="interp")
    vel = np.diff(giver, axis=0) * demo.rate_hz
    return np.concatenate([vel, vel[-1:]], axis=0)


class OnlineFeatures:
    """Step object computing one input vector per observation, equal to the batch
    :func:`input_features`; state is a fixed window of recent receiver positions.

    It runs once per control cycle on single 3-vectors, where numpy's per-call overhead is
    the whole cost: the window is updated in place, the differentiator's taps carry the
    rate (the batch multiplies by it after summing: equal to rounding), and the distances
    are taken in plain floats (:func:`_distances_m`).
    """

    def __init__(self, layout: FeatureLayout, rate_hz: float, dist_ref_m: NDArray[np.float64]) -> None:
        if not rate_hz > 0:
            raise ValueError("rate_hz must be positive")
        self.layout = layout
        self.rate_hz = rate_hz
        self.dist_ref_m = np.asarray(dist_ref_m, dtype=float)
        self._dist_ref = self.dist_ref_m.tolist()
        self._coef_per_s = causal_derivative_coefficients(layout.window_samples(rate_hz)) * rate_hz
        self._window = np.zeros((len(self._coef_per_s), 6))
        self._started = False

    def reset(self) -> None:
        self._started = False

    @property
    def state_bytes(self) -> int:
        return int(self._window.nbytes)

    def step(self, receiver_left: NDArray[np.float64], receiver_right: NDArray[np.float64],
             giver_left: NDArray[np.float64], giver_right: NDArray[np.float64], obj: NDArray[np.float64]) -> NDArray[np.float64]:
        """Input features for this sample (all arguments (3,) metres, robot world frame)."""
        window = self._window
        if self._started:
            window[1:] = window[:-1]
        window[0, :3], window[0, 3:] = receiver_left, receiver_right
        if not self._started:  # the first sample fills the window: the receiver has been still
            window[1:] = window[0]
            self._started = True
        vel = self._coef_per_s @ window
        receiver, giver = window[0].tolist(), _floats(giver_left) + _floats(giver_right)
        values: list[float] = []
        for block in self.layout.inputs:
            if block == "receiver_pos":
                values += receiver
            elif block == "receiver_vel":
                values += vel.tolist()
            elif block == "giver_pos":
                values += giver
            else:
                values += _distances_m(receiver, giver, _floats(obj), self._dist_ref)
        return np.array(values)


def _floats(v: NDArray[np.float64]) -> list[float]:
    return np.asarray(v, dtype=float).tolist()  # type: ignore[no-any-return]


def _distances_m(receiver: list[float], giver: list[float], obj: list[float], ref_m: list[float]) -> list[float]:
    """:func:`distances` minus ``ref_m`` for one sample, in plain floats (hands left xyz then right
    xyz). Same operations in the same order as the array version (a row of three squares is
    summed left to right), so the same bits, at a fraction of numpy's per-call cost."""
    (lx, ly, lz, rx, ry, rz), (glx, gly, glz, grx, gry, grz), (ox, oy, oz) = receiver, giver, obj
    gx, gy, gz = 0.5 * (glx + grx), 0.5 * (gly + gry), 0.5 * (glz + grz)
    mx, my, mz = 0.5 * (lx + rx), 0.5 * (ly + ry), 0.5 * (lz + rz)
    return [_length(gx - mx, gy - my, gz - mz) - ref_m[0], _length(ox - gx, oy - gy, oz - gz) - ref_m[1],
            _length(ox - mx, oy - my, oz - mz) - ref_m[2]]


def _length(x: float, y: float, z: float) -> float:
    return math.sqrt(x * x + y * y + z * z)  # not math.hypot: that rounds differently from the array version
