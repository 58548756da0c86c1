"""Train the default handover model from a dataset folder and write model + model card."""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shared.data.dataset import LoadOptions, LoadSummary, load_dataset
from shared.data.demonstration import Demonstration, resample
from shared.errors import DatasetError
from shared.learning.features import (
    FeatureLayout,
    Normaliser,
    holding_offset,
    input_features,
    mid_transfer_distances,
    output_features,
    transfer_offset,
)
from shared.learning.fitting import FitOptions, fit_em, fit_supervised, split_phases, sub_state_phases
from shared.learning.likeness import HandoverTrack, HumanReference, transfer_height_ratio
from shared.learning.forward import forward
from shared.learning.model import PHASE_NAMES, TrainedModel, save_model, state_names

TrainProgress = Callable[[str, float], None]
"""Called as ``progress(stage, fraction_done)``."""


@dataclass(frozen=True)
class TrainConfig:
    """Everything that shapes a model; recorded in its card. The HSMM has
    ``substates_per_phase`` states per labelled phase (``fit.n_states`` is set from it)."""

    rate_hz: float = 30.0
    layout: FeatureLayout = field(default_factory=FeatureLayout)
    fit: FitOptions = field(default_factory=FitOptions)
    substates_per_phase: int = 4
    em_iterations: int = 0
    train_pairs: tuple[str, ...] | None = None
    load: LoadOptions = field(default_factory=LoadOptions)

    def __post_init__(self) -> None:
        if not self.rate_hz > 0 or self.em_iterations < 0 or self.substates_per_phase < 1:
            raise ValueError("rate_hz must be > 0, em_iterations >= 0 and substates_per_phase >= 1")


@dataclass(frozen=True)
class TrainReport:
    """Where the model went and how the fit went."""

    model_path: Path
    card_path: Path
    train_pairs: tuple[str, ...]
    held_out_pairs: tuple[str, ...]
    n_demonstrations: int
    log_likelihood_per_frame: float
    train_phase_accuracy: float
    training_time_s: float
    summary: LoadSummary


def choose_train_pairs(demos: list[Demonstration], requested: tuple[str, ...] | None) -> tuple[str, ...]:
    """The requested pairs, else the pair with most demonstrations (the paper used one pair)."""
    pairs = sorted({d.pair for d in demos})
    if requested is not None:
        unknown = [p for p in requested if p not in pairs]
        if unknown:
            raise DatasetError(f"train pairs {unknown} not in dataset; available: {pairs}")
        return tuple(requested)
    counts = {p: sum(d.pair == p for d in demos) for p in pairs}
    return (max(pairs, key=lambda p: (counts[p], -pairs.index(p))),)


def fit_model(demos: list[Demonstration], config: TrainConfig) -> tuple[TrainedModel, dict[str, Any]]:
    """Fit on already-loaded demonstrations; returns the model and fit diagnostics."""
    at_rate = [resample(d, config.rate_hz) for d in demos]
    dist_ref_m = np.mean([mid_transfer_distances(d) for d in at_rate], axis=0)
    joint = [np.hstack([input_features(d, config.layout, dist_ref_m), output_features(d)]) for d in at_rate]
    normaliser = Normaliser.fit(np.concatenate(joint))
    sequences = [normaliser.apply(j) for j in joint]
    labels = [d.phase for d in at_rate]
    per_phase = config.substates_per_phase
    fit = dataclasses.replace(config.fit, n_states=len(PHASE_NAMES) * per_phase)
    hsmm = fit_supervised(sequences, [split_phases(lab, per_phase) for lab in labels], config.rate_hz, fit)
    em_history: list[float] = []
    if config.em_iterations:
        hsmm, em_history = fit_em(hsmm, sequences, config.rate_hz, config.em_iterations, fit)
    offset_m = np.mean([transfer_offset(d) for d in at_rate], axis=0)
    model = TrainedModel(hsmm, config.layout, normaliser, dist_ref_m, config.rate_hz, offset_m,
                         sub_state_phases(len(PHASE_NAMES), per_phase),
                         np.mean([holding_offset(d) for d in at_rate], axis=0), meeting_height(demos))
    marginal = hsmm.marginal(model.input_dims)
    table_joint, table_in = hsmm.duration_table(config.rate_hz), marginal.duration_table(config.rate_hz)
    ll = sum(forward(hsmm, hsmm.log_emission(s), table_joint).log_likelihood for s in sequences)
    hits = sum(int(np.sum(model.phase_probabilities(forward(marginal, marginal.log_emission(s[:, model.input_dims]),
                                                            table_in).state_probabilities).argmax(axis=1) == lab))
               for s, lab in zip(sequences, labels))
    n_frames = sum(len(s) for s in sequences)
    return model, {"log_likelihood": ll, "log_likelihood_per_frame": ll / n_frames,
                   "train_phase_accuracy": hits / n_frames, "frames": n_frames, "em_log_likelihood": em_history}


def meeting_height(demos: list[Demonstration]) -> tuple[float, float] | None:
    """(share of the two statures at which the givers of ``demos`` hand over, their median
    stature): the model's ``meeting_height``; None when a stature is missing."""
    ratio = transfer_height_ratio([HandoverTrack.from_demonstration(d) for d in demos])
    if ratio is None:
        return None
    return ratio, float(np.median([d.giver_height_m for d in demos]))


def train(dataset_dir: str | Path, out_path: str | Path, config: TrainConfig | None = None,
          progress: TrainProgress | None = None) -> TrainReport:
    """Load ``dataset_dir``, fit on the training pairs, write ``out_path`` (.npz) and the
    model card (same name, .json). Pairs not trained on are listed as held out."""
    cfg = config or TrainConfig()
    started = time.perf_counter()
    report = progress or (lambda stage, frac: None)
    report("load", 0.0)
    demos, summary = load_dataset(dataset_dir, options=cfg.load)
    if not demos:
        raise DatasetError(f"no usable demonstration under {dataset_dir}:\n{summary.describe()}")
    train_pairs = choose_train_pairs(demos, cfg.train_pairs)
    used = [d for d in demos if d.pair in train_pairs]
    held_out = tuple(sorted({d.pair for d in demos} - set(train_pairs)))
    report("fit", 0.3)
    model, diag = fit_model(used, cfg)
    elapsed = time.perf_counter() - started
    card = _card(model, cfg, dataset_dir, used, train_pairs, held_out, summary, diag, elapsed)
    # every human giver of the dataset, not only the training pair: one pair has one receiver,
    # and a transfer-height law needs receivers of different heights (docs/learning.md)
    giver_height_m = None if model.meeting_height is None else model.meeting_height[1]
    card["human_reference"] = HumanReference.from_demonstrations(demos, giver_height_m).to_dict()
    model = dataclasses.replace(model, card=card)
    out_path = Path(out_path)
    save_model(model, out_path)
    card_path = out_path.with_suffix(".json")
    card_path.write_text(json.dumps(card, indent=2) + "\n", encoding="utf-8")
    report("done", 1.0)
    return TrainReport(out_path, card_path, train_pairs, held_out, len(used), diag["log_likelihood_per_frame"],
                       diag["train_phase_accuracy"], elapsed, summary)


def _card(model: TrainedModel, cfg: TrainConfig, dataset_dir: str | Path, used: list[Demonstration],
          train_pairs: tuple[str, ...], held_out: tuple[str, ...], summary: LoadSummary,
          diag: dict[str, Any], elapsed_s: float) -> dict[str, Any]:
    hsmm = model.hsmm
    return {
        "model": "explicit-duration HSMM + GMR, giver hand velocities from receiver features",
        "rate_hz": cfg.rate_hz,
        "states": list(state_names(model.phase_of_state)),
        "substates_per_phase": cfg.substates_per_phase,
        "features": {**model.layout.to_dict(),
                     "input_blocks": {"receiver_pos": "receiver L/R hand position (m)",
                                      "receiver_vel": "receiver L/R hand velocity, causal Savitzky-Golay (m/s)",
                                      "distances": "giver<->receiver hand centres, object<->giver, object<->receiver "
                                                   "minus dist_ref_m (m)",
                                      "giver_pos": "giver (robot) L/R hand position (m)"},
                     "dist_ref_m": model.dist_ref_m.round(4).tolist(),
                     "dist_ref": "mean over training demonstrations of the distances at the middle transfer frame",
                     "transfer_offset_m": model.transfer_offset_m.round(4).tolist(),
                     "transfer_offset": "mean over training demonstrations of the facing receiver hand minus the giver "
                                        "hand at the middle transfer frame (left xyz, right xyz); the planner's "
                                        "transfer coupling aims there",
                     "holding_offset_m": model.holding_offset_m.round(4).tolist(),
                     "holding_offset": "mean over training demonstrations of the object centre minus the giver's hand "
                                       "centre before the transfer; a robot's TCPs are taken this far ahead of the "
                                       "hand markers the features were learnt on",
                     "normalisation": "z-score per joint dimension (mean/std stored in the .npz)"},
        "meeting_height": None if model.meeting_height is None else {
            "ratio": round(model.meeting_height[0], 4), "giver_height_m": round(model.meeting_height[1], 3),
            "law": "the training givers' hand-centre height at transfer = ratio x (giver + receiver stature); "
                   "the hsmm planner brings the held object there as the gap to the receiver closes"},
        "hsmm": {"init": hsmm.init.round(4).tolist(), "transition": hsmm.transition.round(4).tolist(),
                 "duration_mean_s": hsmm.duration_mean_s.round(4).tolist(),
                 "duration_std_s": hsmm.duration_std_s.round(4).tolist(),
                 "covariance": f"full, ridge {cfg.fit.cov_reg} (normalised units)"},
        "data": {"dataset": str(dataset_dir), "train_pairs": list(train_pairs), "held_out_pairs": list(held_out),
                 "demonstrations": [d.name for d in used], "n_demonstrations": len(used),
                 "files_skipped": [r.path for r in summary.skipped], "files_ignored": len(summary.ignored)},
        "fit": {"method": "supervised from phase labels" + (f" + {cfg.em_iterations} EM iterations" if cfg.em_iterations else ""),
                **{k: (round(v, 4) if isinstance(v, float) else v) for k, v in diag.items()},
                "training_time_s": round(elapsed_s, 3)},
    }
