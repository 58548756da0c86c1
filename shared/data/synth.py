"""Synthetic demonstrations written in the published dataset's exact layout.

The project cannot ship the 9 GB dataset, so it ships takes made here from the
human-motion model in :mod:`shared.data.motion`, written through the same 355-column
header, Motive's y-up frame, 120 fps, occlusion gaps and blank labels, so the real
loader path is the one exercised by tests and training.
"""

from __future__ import annotations

import gzip
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from shared.data import columns as C
from shared.data.frames import WorldFromMotive
from shared.data.motion import HandoverMotion, Person, min_jerk, simulate_handover
from shared.data.objects import BIMANUAL_OBJECTS, SINGLE_OBJECTS

ProgressCallback = Callable[[int, int, str], None]
"""Called as ``progress(done, total, file_name)`` after each written take."""

MEASUREMENTS_FILE = "participant_anthropomorphic_measurements.csv"

_BONE_HEIGHTS = {"Hip": (0.52, 0.2), "Ab": (0.60, 0.4), "Chest": (0.72, 0.7), "Neck": (0.83, 0.9), "Head": (0.92, 1.0)}
"""Bone height as a fraction of body height, and the fraction of the lean it follows."""

_MARKER_PARENTS: dict[str, tuple[str, tuple[float, float, float]]] = {
    "HeadTop": ("Head", (0.0, 0.0, 0.10)), "HeadFront": ("Head", (0.09, 0.0, 0.04)),
    "HeadSide": ("Head", (0.0, 0.08, 0.03)), "BackTop": ("Neck", (-0.08, 0.0, -0.03)),
    "BackLeft": ("Chest", (-0.1, 0.08, 0.0)), "BackRight": ("Chest", (-0.1, -0.08, 0.0)),
    "Chest": ("Chest", (0.1, 0.0, 0.02)), "WaistLFront": ("Hip", (0.09, 0.12, 0.05)),
    "WaistRFront": ("Hip", (0.09, -0.12, 0.05)), "WaistLBack": ("Hip", (-0.09, 0.1, 0.06)),
    "WaistRBack": ("Hip", (-0.09, -0.1, 0.06)),
}
for _s, _sign in (("L", 1.0), ("R", -1.0)):
    _MARKER_PARENTS |= {
        f"{_s}ShoulderTop": (f"{_s}Shoulder", (0.0, 0.0, 0.05)),
        f"{_s}ShoulderBack": (f"{_s}Shoulder", (-0.06, 0.0, 0.0)),
        f"{_s}UArmHigh": (f"{_s}UArm", (0.0, _sign * 0.05, -0.08)),
        f"{_s}ElbowOut": (f"{_s}FArm", (0.0, _sign * 0.04, 0.0)),
        f"{_s}FArmHigh": (f"{_s}FArm", (0.05, _sign * 0.03, 0.0)),
        f"{_s}WristOut": (f"{_s}Hand", (-0.05, _sign * 0.03, 0.0)),
        f"{_s}WristIn": (f"{_s}Hand", (-0.05, -_sign * 0.02, 0.0)),
        f"{_s}HandOut": (f"{_s}Hand", (0.03, _sign * 0.03, 0.0)),
    }
assert set(_MARKER_PARENTS) == set(C.MARKERS)


@dataclass(frozen=True)
class SynthConfig:
    """What to generate. The first pair does every object ``repetitions`` times (the
    paper's training set) plus the ``single`` takes; later pairs, meant to be held out,
    do ``held_out_objects`` objects once (all when None)."""

    objects: tuple[str, ...] = tuple(BIMANUAL_OBJECTS)
    repetitions: int = 2
    held_out_objects: int | None = None
    single_objects: tuple[str, ...] = ()
    rate_hz: float = 120.0
    missing_fraction: float = 0.0065
    blank_label_runs: int = 2
    compress: bool = False

    def __post_init__(self) -> None:
        unknown = [o for o in self.objects if o not in BIMANUAL_OBJECTS]
        if unknown or not self.objects:
            raise ValueError(f"unknown objects {unknown}; valid: {sorted(BIMANUAL_OBJECTS)}")
        bad_single = [o for o in self.single_objects if o not in SINGLE_OBJECTS]
        if bad_single:
            raise ValueError(f"unknown single objects {bad_single}; valid: {sorted(SINGLE_OBJECTS)}")
        if self.repetitions < 1 or self.rate_hz <= 0 or not 0 <= self.missing_fraction < 0.2:
            raise ValueError("repetitions >= 1, rate_hz > 0 and 0 <= missing_fraction < 0.2 required")


@dataclass(frozen=True)
class SynthReport:
    """What was written: file paths, handover count and bytes on disk."""

    files: tuple[Path, ...]
    handovers: int
    bytes_written: int
    participants: dict[str, Person] = field(default_factory=dict)


def write_synthetic_dataset(
    out_dir: str | Path, *, pairs: int = 3, seed: int = 0, config: SynthConfig | None = None,
    progress: ProgressCallback | None = None,
) -> SynthReport:
    """Write ``pairs`` pair folders ``Pab_Pcd/OptiTrack_Global_Frame/*.csv`` plus the
    measurements file under ``out_dir``; deterministic for a given seed and config."""
    if pairs < 1:
        raise ValueError(f"pairs must be >= 1, got {pairs}")
    cfg = config or SynthConfig()
    rng = np.random.default_rng(seed)
    root = Path(out_dir)
    root.mkdir(parents=True, exist_ok=True)
    people: dict[str, Person] = {}
    plan: list[tuple[str, str, str, str, int]] = []
    for p in range(pairs):
        giver_id, receiver_id = f"P{7 + 2 * p:02d}", f"P{8 + 2 * p:02d}"
        for pid in (giver_id, receiver_id):
            height = rng.uniform(1.55, 1.95)
            people[pid] = Person(height, height * rng.uniform(0.97, 1.05))
        objects = cfg.objects if p == 0 or cfg.held_out_objects is None else tuple(
            rng.choice(cfg.objects, size=min(cfg.held_out_objects, len(cfg.objects)), replace=False))
        reps = cfg.repetitions if p == 0 else 1
        plan += [(giver_id, receiver_id, "double", str(o), reps) for o in objects]
        plan += [(giver_id, receiver_id, "single", o, 1) for o in cfg.single_objects if p == 0]
    files: list[Path] = []
    handovers = 0
    for done, (giver_id, receiver_id, kind, obj_name, reps) in enumerate(plan, start=1):
        folder = root / f"{giver_id}_{receiver_id}" / "OptiTrack_Global_Frame"
        folder.mkdir(parents=True, exist_ok=True)
        suffix = ".csv.gz" if cfg.compress else ".csv"
        path = folder / f"{giver_id}_{receiver_id}_{kind}_{obj_name}{suffix}"
        obj = (BIMANUAL_OBJECTS if kind == "double" else SINGLE_OBJECTS)[obj_name]
        motions = [simulate_handover(rng, people[giver_id], people[receiver_id], obj, cfg.rate_hz) for _ in range(reps)]
        text = _take_csv(rng, giver_id, receiver_id, people, motions, cfg)
        if cfg.compress:
            with gzip.open(path, "wt", encoding="utf-8", compresslevel=9) as fh:
                fh.write(text)
        else:
            path.write_text(text, encoding="utf-8")
        files.append(path)
        handovers += reps if kind == "double" else 0
        if progress is not None:
            progress(done, len(plan), path.name)
    _write_measurements(root / MEASUREMENTS_FILE, people, rng)
    size = sum(f.stat().st_size for f in files) + (root / MEASUREMENTS_FILE).stat().st_size
    return SynthReport(tuple(files), handovers, size, people)


def _write_measurements(path: Path, people: dict[str, Person], rng: np.random.Generator) -> None:
    lines = ["Participant,Height (m),Weight (kg),Arm span (m),Waist height (m)"]
    for pid, person in sorted(people.items()):
        weight = 22.0 * person.height_m**2 * rng.uniform(0.85, 1.2)
        lines.append(f"{pid},{person.height_m:.3f},{weight:.1f},{person.arm_span_m:.3f},{0.58 * person.height_m:.3f}")
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def _concatenate(motions: Sequence[HandoverMotion], rate_hz: float) -> dict[str, NDArray[np.float64]]:
    """Join handovers of one take, blending everything during an unlabelled reset between them."""
    keys = ("giver_left", "giver_right", "receiver_left", "receiver_right", "object")
    parts: dict[str, list[NDArray[np.float64]]] = {k: [] for k in (*keys, "g_lean", "r_lean", "r_base", "phase")}
    for i, m in enumerate(motions):
        if i > 0:
            prev, n = motions[i - 1], int(round(0.8 * rate_hz))
            s = min_jerk(np.linspace(0.0, 1.0, n))[:, None]
            for k in keys:
                parts[k].append(getattr(prev, k)[-1] + s * (getattr(m, k)[0] - getattr(prev, k)[-1]))
            parts["g_lean"].append(np.zeros(n))
            parts["r_lean"].append(np.zeros(n))
            parts["r_base"].append(prev.standing_distance_m + s[:, 0] * (m.standing_distance_m - prev.standing_distance_m))
            parts["phase"].append(np.full(n, -1.0))
        for k in keys:
            parts[k].append(getattr(m, k))
        parts["g_lean"].append(m.giver_lean_m)
        parts["r_lean"].append(m.receiver_lean_m)
        parts["r_base"].append(np.full(len(m.time_s), m.standing_distance_m))
        parts["phase"].append(m.phase.astype(float))
    return {k: np.concatenate(v) for k, v in parts.items()}


def _skeleton(hands: tuple[NDArray[np.float64], NDArray[np.float64]], base_x: NDArray[np.float64],
              lean: NDArray[np.float64], facing: float, height_m: float) -> dict[str, NDArray[np.float64]]:
    """World-frame bone positions of one person (facing = +1 toward +x, -1 toward -x)."""
    n = len(base_x)
    fwd, left, up = np.array([facing, 0.0, 0.0]), np.array([0.0, facing, 0.0]), np.array([0.0, 0.0, 1.0])
    base = np.stack([base_x, np.zeros(n), np.zeros(n)], axis=1)
    bones = {b: base + frac * height_m * up + follow * lean[:, None] * fwd for b, (frac, follow) in _BONE_HEIGHTS.items()}
    for side, sign, hand in (("L", 1.0, hands[0]), ("R", -1.0, hands[1])):
        shoulder = bones["Chest"] + 0.1 * height_m * up + sign * 0.11 * height_m * left
        bones[f"{side}Shoulder"] = shoulder
        bones[f"{side}UArm"] = shoulder + sign * 0.02 * left - 0.02 * up
        bones[f"{side}FArm"] = 0.5 * (shoulder + hand) - 0.06 * up + sign * 0.05 * left
        bones[f"{side}Hand"] = hand
    return bones


def _take_csv(rng: np.random.Generator, giver_id: str, receiver_id: str, people: dict[str, Person],
              motions: Sequence[HandoverMotion], cfg: SynthConfig) -> str:
    """Render one take as CSV text: Motive frame, occlusion gaps, a few blank labels."""
    take = _concatenate(motions, cfg.rate_hz)
    n = len(take["phase"])
    frame = WorldFromMotive(np.array([rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), 0.0]),
                            float(rng.choice([0.0, np.pi]) + rng.normal(0.0, 0.08)))
    people_bones = {
        giver_id: (_skeleton((take["giver_left"], take["giver_right"]), np.zeros(n), take["g_lean"], 1.0,
                             people[giver_id].height_m), 0.0),
        receiver_id: (_skeleton((take["receiver_left"], take["receiver_right"]), take["r_base"], take["r_lean"], -1.0,
                                people[receiver_id].height_m), np.pi),
    }
    blocks: list[NDArray[np.float64]] = []
    for pid, (bones, yaw_world) in people_bones.items():
        yaw = yaw_world + frame.yaw_rad
        quat = np.array([0.0, np.sin(-yaw / 2), 0.0, np.cos(-yaw / 2)])  # about Motive's y (up), xyzw
        facing = 1.0 if yaw_world == 0.0 else -1.0
        for bone in C.BONES:
            blocks.append(frame.inverse(bones[bone]))
            blocks.append(np.tile(quat, (n, 1)) + rng.normal(0.0, 0.002, (n, 4)))
        for marker in C.MARKERS:
            parent, (f, l, u) = _MARKER_PARENTS[marker]
            blocks.append(frame.inverse(bones[parent] + np.array([facing * f, facing * l, u])))
    blocks.append(frame.inverse(take["object"]))
    blocks.append(np.tile([0.0, np.sin(-frame.yaw_rad / 2), 0.0, np.cos(-frame.yaw_rad / 2)], (n, 1)))
    values = np.concatenate(blocks, axis=1)
    values[:, :] += rng.normal(0.0, 0.0004, values.shape)  # marker jitter, ~0.4 mm
    _occlude(rng, values, cfg.missing_fraction)
    labels = [_labels_with_blanks(rng, take["phase"], cfg.blank_label_runs) for _ in range(2)]
    return _render(values, labels, cfg.rate_hz, C.all_columns(giver_id, receiver_id))


def _group_slices() -> list[slice]:
    """Column groups that disappear together when a body is occluded (bone, marker, object)."""
    groups, col = [], 0
    for _ in range(2):
        for _ in C.BONES:
            groups.append(slice(col, col + 7))
            col += 7
        for _ in C.MARKERS:
            groups.append(slice(col, col + 3))
            col += 3
    groups.append(slice(col, col + 7))
    return groups


def _occlude(rng: np.random.Generator, values: NDArray[np.float64], fraction: float) -> None:
    """Blank bursts of 2-24 frames (<= 0.2 s) in random column groups, ~``fraction`` of cells."""
    n, width = values.shape
    groups = _group_slices()
    target = fraction * n * width
    blanked = 0.0
    while blanked < target:
        g = groups[rng.integers(len(groups))]
        length = int(rng.integers(2, 25))
        start = int(rng.integers(0, max(1, n - length)))
        values[start : start + length, g] = np.nan
        blanked += length * (g.stop - g.start)


def _labels_with_blanks(rng: np.random.Generator, phase: NDArray[np.float64], runs: int) -> list[str]:
    text = ["" if p < 0 else C.PHASE_NAMES[int(p)] for p in phase]
    for _ in range(runs):
        start, length = int(rng.integers(0, len(text))), int(rng.integers(1, 7))
        text[start : start + length] = [""] * len(text[start : start + length])
    return text


def _render(values: NDArray[np.float64], labels: list[list[str]], rate_hz: float, header: list[str]) -> str:
    cells = np.char.mod("%.4f", values)
    cells[np.isnan(values)] = ""
    lines = [",".join(header)]
    for i, row in enumerate(cells):
        lines.append(f"{i},{labels[0][i]},{labels[1][i]},{i / rate_hz:.5f}," + ",".join(row))
    return "\n".join(lines) + "\n"
