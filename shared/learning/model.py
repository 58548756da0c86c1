"""A trained handover model and its file format (.npz of arrays + one JSON string; no pickle)."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.errors import ModelError
from shared.learning.features import OUTPUT_DIM, FeatureLayout, Normaliser
from shared.learning.hsmm import HsmmParams

MODEL_FORMAT = "handover-hsmm"
MODEL_VERSION = 4
"""2: adds ``transfer_offset_m`` (the transfer coupling); 3: adds ``phase_of_state`` (sub-states
per phase) and ``holding_offset_m``; 4: adds ``meeting_height`` (the transfer height's share of
the two statures). An older model must be retrained."""
PHASE_NAMES = ("reach", "transfer", "retreat")
"""The labelled phases, in label order; the planners report one probability per phase."""
_ARRAYS = ("init", "transition", "means", "covs", "duration_mean_s", "duration_std_s")


def state_names(phase_of_state: NDArray[np.int64]) -> tuple[str, ...]:
    """``reach``, ``transfer``, ... for one state per phase, else ``reach.1``, ``reach.2``, ..."""
    phases = [int(p) for p in phase_of_state]
    if len(set(phases)) == len(phases):
        return tuple(PHASE_NAMES[p] for p in phases)
    rank = [phases[:i + 1].count(p) for i, p in enumerate(phases)]
    return tuple(f"{PHASE_NAMES[p]}.{r}" for p, r in zip(phases, rank))


@dataclass(frozen=True)
class TrainedModel:
    """HSMM over normalised [input, output] features plus what the features need at run
    time: layout, normaliser, mid-transfer distance references, training rate."""

    hsmm: HsmmParams
    layout: FeatureLayout
    normaliser: Normaliser
    dist_ref_m: NDArray[np.float64]
    rate_hz: float
    transfer_offset_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(6))
    """(6,) mean over training of (receiver hand facing each giver hand - giver hand) at the
    middle transfer frame: left then right giver hand. Where the giver's hands sit relative
    to the receiver's while both hold the object; the planner's transfer coupling aims there."""
    phase_of_state: NDArray[np.int64] = field(default_factory=lambda: np.arange(len(PHASE_NAMES)))
    """(K,) the labelled phase each HSMM state belongs to. A phase may own several states in
    sequence (its sub-states: the start and the end of a reach move differently); the phase
    probability is the sum of its states' (:meth:`phase_probabilities`)."""
    holding_offset_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    """(3,) mean over training of the object's centre minus the giver's hand centre before the
    transfer (:func:`~shared.learning.features.holding_offset`). The features were learnt on
    hand markers, which sit behind the object; a robot's TCPs hold it at its centre, so the
    planner sees a robot's hands this much further back (``HsmmPlanner(tcp_hands=True)``)."""
    meeting_height: tuple[float, float] | None = None
    """(ratio, giver stature [m]): the training givers' transfer height is ``ratio`` x (giver +
    receiver stature) (:func:`~shared.learning.likeness.transfer_height_ratio`), and the robot
    stands in for a giver of that stature. None when the training data has no statures. GMR
    cannot learn it from one training pair (one receiver), the ratio it can."""
    card: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        joint = self.layout.input_dim + OUTPUT_DIM
        if self.hsmm.dim != joint or self.normaliser.mean.shape != (joint,):
            raise ModelError(f"model dimension {self.hsmm.dim} does not match layout {self.layout.inputs} "
                             f"(expects {joint} = {self.layout.input_dim} inputs + {OUTPUT_DIM} outputs)")
        if np.shape(self.dist_ref_m) != (3,) or not self.rate_hz > 0:
            raise ModelError("dist_ref_m must have 3 values and rate_hz be positive")
        if np.shape(self.transfer_offset_m) != (6,) or not np.all(np.isfinite(self.transfer_offset_m)):
            raise ModelError("transfer_offset_m must have 6 finite values (left xyz, right xyz)")
        if np.shape(self.holding_offset_m) != (3,) or not np.all(np.isfinite(self.holding_offset_m)):
            raise ModelError("holding_offset_m must have 3 finite values (x, y, z)")
        if self.meeting_height is not None:
            ratio, giver_m = self.meeting_height
            if not (0.0 < ratio < 1.0 and 0.5 < giver_m < 2.5):
                raise ModelError(f"meeting_height must be (ratio in (0, 1), giver stature in (0.5, 2.5) m), "
                                 f"got {self.meeting_height!r}")
            object.__setattr__(self, "meeting_height", (float(ratio), float(giver_m)))
        owners = np.asarray(self.phase_of_state)
        if (owners.shape != (self.hsmm.n_states,) or not np.issubdtype(owners.dtype, np.integer)
                or set(owners.tolist()) != set(range(len(PHASE_NAMES)))):
            raise ModelError(f"phase_of_state must give each of the {self.hsmm.n_states} states one of the phases "
                             f"0..{len(PHASE_NAMES) - 1} and leave none without a state, got {owners.tolist()}")
        object.__setattr__(self, "_phase_sum", np.eye(len(PHASE_NAMES))[owners].T)

    def phase_probabilities(self, state_probabilities: NDArray[np.float64]) -> NDArray[np.float64]:
        """(..., 3) phase probabilities from (..., K) state probabilities."""
        phase_sum: NDArray[np.float64] = self._phase_sum  # type: ignore[attr-defined]
        return np.asarray(state_probabilities) @ phase_sum.T

    def meeting_height_m(self, receiver_height_m: float | None, giver_height_m: float | None = None) -> float | None:
        """Hand-centre height [m] at which a giver (default: of the training givers' stature)
        hands to a receiver this tall [m]: None without a learnt ratio or a receiver stature."""
        if self.meeting_height is None or receiver_height_m is None:
            return None
        ratio, training_giver_m = self.meeting_height
        giver_m = training_giver_m if giver_height_m is None else float(giver_height_m)
        return ratio * (giver_m + float(receiver_height_m))

    @property
    def input_dims(self) -> NDArray[np.int64]:
        return np.arange(self.layout.input_dim)

    @property
    def output_dims(self) -> NDArray[np.int64]:
        return np.arange(self.layout.input_dim, self.layout.input_dim + OUTPUT_DIM)


def save_model(model: TrainedModel, path: str | Path) -> Path:
    """Write the .npz; the model card (``model.card``) goes into it as JSON as well."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {"format": MODEL_FORMAT, "version": MODEL_VERSION, "layout": model.layout.to_dict(),
            "rate_hz": model.rate_hz, "card": model.card}
    arrays = {name: getattr(model.hsmm, name) for name in _ARRAYS}
    with path.open("wb") as fh:
        np.savez(fh, **arrays, norm_mean=model.normaliser.mean, norm_std=model.normaliser.std,
                 dist_ref_m=model.dist_ref_m, transfer_offset_m=model.transfer_offset_m,
                 phase_of_state=model.phase_of_state, holding_offset_m=model.holding_offset_m,
                 meeting_height=np.array(model.meeting_height or (np.nan, np.nan)), meta_json=np.array(json.dumps(meta)))
    return path


def load_model(path: str | Path) -> TrainedModel:
    """Read a model written by :func:`save_model`; ModelError says what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: model file not found")
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ModelError(f"{path}: not a readable model .npz ({exc})") from exc
    needed = (*_ARRAYS, "norm_mean", "norm_std", "dist_ref_m", "meta_json")
    missing = [k for k in needed if k not in data]
    if missing:
        raise ModelError(f"{path}: missing arrays {missing}")
    try:
        meta = json.loads(str(data["meta_json"]))
    except json.JSONDecodeError as exc:
        raise ModelError(f"{path}: corrupt metadata ({exc})") from exc
    if meta.get("format") != MODEL_FORMAT or meta.get("version") != MODEL_VERSION:
        raise ModelError(f"{path}: format {meta.get('format')!r} v{meta.get('version')!r} is not "
                         f"{MODEL_FORMAT!r} v{MODEL_VERSION}; retrain it with `handover train`")
    missing = [k for k in ("transfer_offset_m", "phase_of_state", "holding_offset_m", "meeting_height") if k not in data]
    if missing:
        raise ModelError(f"{path}: missing arrays {missing}")
    try:
        layout_meta = meta["layout"]
        layout = FeatureLayout(tuple(layout_meta["inputs"]), float(layout_meta["velocity_window_s"]))
        hsmm = HsmmParams(*(data[k] for k in _ARRAYS))
        meeting = data["meeting_height"]
        return TrainedModel(hsmm, layout, Normaliser(data["norm_mean"], data["norm_std"]), data["dist_ref_m"],
                            float(meta["rate_hz"]), data["transfer_offset_m"], data["phase_of_state"],
                            data["holding_offset_m"],
                            None if np.isnan(meeting).any() else (float(meeting[0]), float(meeting[1])),
                            meta.get("card", {}))
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelError(f"{path}: incompatible model ({exc})") from exc
