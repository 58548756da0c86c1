"""Loader for the bimanual handover dataset's folder layout and CSV format.

Layout: ``<root>/Pab_Pcd/OptiTrack_Global_Frame/Pab_Pcd_{double|single}_{object}.csv``
(``.csv.gz`` is read too) and ``<root>/participant_anthropomorphic_measurements.csv``.
Columns are selected by header name, so column order and extra columns do not matter.
Every file found ends up in the :class:`LoadSummary` as used, skipped (with the reason)
or ignored (``single`` takes: this project learns bimanual handovers only).

Phase labels: the ``Giver`` column is used, the ``Receiver`` column fills frames where the
giver's label is blank (the robot plays the giver, so the giver's phase is the one the
model must recognise). Short blank runs take the nearest label; long blank stretches are
cut out, and a take is split into handovers at each retreat -> reach transition.
"""

from __future__ import annotations

import csv
import gzip
import io
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from shared.data import columns as C
from shared.data.demonstration import Demonstration
from shared.data.frames import WorldFromMotive
from shared.data.gaps import fill_gaps, fill_labels, nan_runs
from shared.errors import DatasetError

MEASUREMENTS_FILE = "participant_anthropomorphic_measurements.csv"
TAKE_NAME = re.compile(r"^(P\d+)_(P\d+)_(double|single)_([A-Za-z0-9]+)\.csv(\.gz)?$")
_LABELS = {name: i for i, name in enumerate(C.PHASE_NAMES)}


@dataclass(frozen=True)
class LoadOptions:
    """How lenient the loader is. ``long_gaps``: 'interpolate' (fill and warn) or 'skip'."""

    max_gap_s: float = 0.25
    long_gaps: Literal["interpolate", "skip"] = "interpolate"
    min_handover_s: float = 0.5

    def __post_init__(self) -> None:
        if not self.max_gap_s >= 0:
            raise ValueError("max_gap_s must be >= 0")
        if self.long_gaps not in ("interpolate", "skip"):
            raise ValueError(f"long_gaps must be 'interpolate' or 'skip', got {self.long_gaps!r}")


@dataclass(frozen=True)
class Anthropometrics:
    """One participant's measurements (metres); None where the file lacks a column."""

    height_m: float | None
    arm_span_m: float | None


@dataclass(frozen=True)
class FileRecord:
    """The fate of one file found under the dataset root."""

    path: str
    status: Literal["used", "skipped", "ignored"]
    reason: str = ""
    demonstrations: int = 0
    warnings: tuple[str, ...] = ()


@dataclass(frozen=True)
class LoadSummary:
    """Every file seen, so nothing is ever dropped silently."""

    root: str
    records: tuple[FileRecord, ...] = field(default_factory=tuple)

    def by_status(self, status: str) -> tuple[FileRecord, ...]:
        return tuple(r for r in self.records if r.status == status)

    @property
    def used(self) -> tuple[FileRecord, ...]:
        return self.by_status("used")

    @property
    def skipped(self) -> tuple[FileRecord, ...]:
        return self.by_status("skipped")

    @property
    def ignored(self) -> tuple[FileRecord, ...]:
        return self.by_status("ignored")

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary (for the CLI and the model card)."""
        return {
            "root": self.root,
            "used": [{"path": r.path, "demonstrations": r.demonstrations, "warnings": list(r.warnings)} for r in self.used],
            "skipped": [{"path": r.path, "reason": r.reason} for r in self.skipped],
            "ignored": [{"path": r.path, "reason": r.reason} for r in self.ignored],
        }

    def describe(self) -> str:
        """Human-readable lines, one per skipped/ignored file."""
        n_demos = sum(r.demonstrations for r in self.used)
        lines = [f"{len(self.used)} files used ({n_demos} handovers), {len(self.skipped)} skipped, "
                 f"{len(self.ignored)} ignored under {self.root}"]
        lines += [f"  skipped {r.path}: {r.reason}" for r in self.skipped]
        lines += [f"  ignored {r.path}: {r.reason}" for r in self.ignored]
        return "\n".join(lines)


def load_measurements(path: str | Path) -> dict[str, Anthropometrics]:
    """Read ``participant_anthropomorphic_measurements.csv`` (participant id first column)."""
    try:
        rows = list(csv.reader(io.StringIO(Path(path).read_text(encoding="utf-8-sig"))))
    except (OSError, UnicodeDecodeError) as exc:
        raise DatasetError(f"{path}: unreadable measurements file ({exc})") from exc
    if len(rows) < 2:
        raise DatasetError(f"{path}: measurements file has no participant rows")
    header = [h.strip().lower() for h in rows[0]]
    height_col = next((i for i, h in enumerate(header) if "height" in h and "waist" not in h), None)
    span_col = next((i for i, h in enumerate(header) if "span" in h), None)
    out: dict[str, Anthropometrics] = {}
    for row in rows[1:]:
        if row and row[0].strip():
            out[row[0].strip()] = Anthropometrics(_cell(row, height_col), _cell(row, span_col))
    return out


def measurements_near(take: str | Path) -> dict[str, Anthropometrics]:
    """The measurements of the dataset a take file belongs to: ``MEASUREMENTS_FILE`` in one of
    the three folders above it (the published layout keeps it at the root, two levels above
    ``Pab_Pcd/OptiTrack_Global_Frame/``); empty when there is none. So a single replayed take
    knows how tall its people are, as the dataset does."""
    for folder in list(Path(take).resolve().parents)[:3]:
        candidate = folder / MEASUREMENTS_FILE
        if candidate.is_file():
            return load_measurements(candidate)
    return {}


def _cell(row: list[str], col: int | None) -> float | None:
    try:
        return float(row[col]) if col is not None else None
    except (IndexError, ValueError):
        return None


def load_take(
    path: str | Path, *, options: LoadOptions | None = None,
    measurements: dict[str, Anthropometrics] | None = None,
) -> tuple[tuple[Demonstration, ...], tuple[str, ...]]:
    """Strictly load one take file into its handovers plus warnings.

    Raises DatasetError naming the problem (bad name, unreadable, empty, missing columns,
    long gaps when ``long_gaps='skip'``, no complete handover).
    """
    opts = options or LoadOptions()
    path = Path(path)
    match = TAKE_NAME.match(path.name)
    if match is None:
        raise DatasetError(f"{path.name}: name is not Pab_Pcd_{{double|single}}_<object>.csv")
    giver, receiver, _, object_name, _ = match.groups()
    header, rows = _read_rows(path)
    index = {name.strip(): i for i, name in enumerate(header)}
    g_skel, r_skel = _skeleton_names(index, giver, receiver)
    wanted = _required_columns(g_skel, r_skel)
    missing = [name for group in wanted.values() for name in group if name not in index]
    missing += [name for name in (C.TIME_COLUMN,) if name not in index]
    if C.GIVER_PHASE_COLUMN not in index and C.RECEIVER_PHASE_COLUMN not in index:
        missing.append(f"{C.GIVER_PHASE_COLUMN} or {C.RECEIVER_PHASE_COLUMN}")
    if missing:
        raise DatasetError(f"{path.name}: missing columns {missing}")

    time_s = _numeric(rows, index[C.TIME_COLUMN])
    if np.isnan(time_s).all():
        raise DatasetError(f"{path.name}: Time column has no value")
    time_s, _ = fill_gaps(time_s[:, None], len(time_s))
    if np.any(np.diff(time_s[:, 0]) <= 0):
        raise DatasetError(f"{path.name}: Time is not strictly increasing")
    rate_hz = (len(time_s) - 1) / float(time_s[-1, 0] - time_s[0, 0])
    max_gap = int(round(opts.max_gap_s * rate_hz))
    warnings: list[str] = []
    data: dict[str, NDArray[np.float64]] = {}
    for key, names in wanted.items():
        raw = np.stack([_numeric(rows, index[n]) for n in names], axis=1)
        try:
            filled, long_runs = fill_gaps(raw, max_gap)
        except ValueError as exc:
            raise DatasetError(f"{path.name}: {names[0].rsplit(':', 1)[0]} has no value at all") from exc
        if long_runs:
            msg = f"{key}: {len(long_runs)} gap(s) longer than {opts.max_gap_s} s (longest {max(long_runs) / rate_hz:.2f} s)"
            if opts.long_gaps == "skip":
                raise DatasetError(f"{path.name}: {msg}")
            warnings.append(msg + ", interpolated")
        data[key] = filled

    labels = _phase_labels(rows, index, path.name, warnings)
    labels, cut = fill_labels(labels, max_gap)
    if cut.any():
        spans = nan_runs(cut)
        warnings.append(f"{len(spans)} unlabelled stretch(es) cut out ({cut.sum() / rate_hz:.2f} s)")
    frame = WorldFromMotive.from_torsos(
        0.5 * (data["giver_hip"] + data["giver_chest"]).mean(axis=0),
        0.5 * (data["receiver_hip"] + data["receiver_chest"]).mean(axis=0),
    )
    world = {k: frame.apply(v) for k, v in data.items()}
    meas = measurements or {}
    demos = []
    for k, (start, stop) in enumerate(_handover_spans(labels, cut)):
        seg = slice(start, stop)
        phase = labels[seg]
        if (stop - start) / rate_hz < opts.min_handover_s or set(np.unique(phase)) != {0, 1, 2}:
            warnings.append(f"frames {start}-{stop}: incomplete handover (phases {sorted(set(phase.tolist()))}), not used")
            continue
        demos.append(Demonstration(
            name=f"{path.name.split('.')[0]}#{k + 1}", giver=giver, receiver=receiver, object_name=object_name,
            time_s=time_s[seg, 0] - time_s[start, 0], giver_left=world["giver_left"][seg],
            giver_right=world["giver_right"][seg], receiver_left=world["receiver_left"][seg],
            receiver_right=world["receiver_right"][seg], object=world["object"][seg], phase=phase,
            rate_hz=rate_hz, giver_height_m=meas.get(giver, Anthropometrics(None, None)).height_m,
            receiver_height_m=meas.get(receiver, Anthropometrics(None, None)).height_m, source=str(path),
        ))
    if not demos:
        raise DatasetError(f"{path.name}: no complete labelled handover (reach, transfer, retreat)")
    return tuple(demos), tuple(warnings)


def load_dataset(
    root: str | Path, *, options: LoadOptions | None = None, pairs: tuple[str, ...] | None = None,
) -> tuple[list[Demonstration], LoadSummary]:
    """Load every ``double`` take under ``root`` (optionally only the given pair folders).

    Bad files are skipped with their reason in the summary, never silently; raises
    DatasetError only when ``root`` is not a directory.
    """
    root = Path(root)
    if not root.is_dir():
        raise DatasetError(f"{root}: dataset folder does not exist")
    meas_path = next(iter(sorted(root.rglob(MEASUREMENTS_FILE))), None)
    records: list[FileRecord] = []
    measurements: dict[str, Anthropometrics] = {}
    if meas_path is not None:
        try:
            measurements = load_measurements(meas_path)
            records.append(FileRecord(str(meas_path), "used", "anthropometric measurements"))
        except DatasetError as exc:
            records.append(FileRecord(str(meas_path), "skipped", str(exc)))
    demos: list[Demonstration] = []
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.name.endswith((".csv", ".csv.gz")) and p.name != MEASUREMENTS_FILE)
    for path in files:
        record, loaded = _load_one(path, options, measurements, pairs)
        records.append(record)
        demos += loaded
    return demos, LoadSummary(str(root), tuple(records))


def _load_one(path: Path, options: LoadOptions | None, measurements: dict[str, Anthropometrics],
              pairs: tuple[str, ...] | None) -> tuple[FileRecord, tuple[Demonstration, ...]]:
    match = TAKE_NAME.match(path.name)
    if path.parent.name != "OptiTrack_Global_Frame":
        return FileRecord(str(path), "ignored", "not in an OptiTrack_Global_Frame folder"), ()
    if match is not None and match.group(3) == "single":
        return FileRecord(str(path), "ignored", "single-handed take; only bimanual (double) takes are learned"), ()
    if match is not None and pairs is not None and f"{match.group(1)}_{match.group(2)}" not in pairs:
        return FileRecord(str(path), "ignored", "pair not selected"), ()
    try:
        demos, warnings = load_take(path, options=options, measurements=measurements)
    except DatasetError as exc:
        return FileRecord(str(path), "skipped", str(exc)), ()
    return FileRecord(str(path), "used", "", len(demos), warnings), demos


def _read_rows(path: Path) -> tuple[list[str], list[list[str]]]:
    try:
        opener = gzip.open if path.name.endswith(".gz") else open
        with opener(path, "rt", encoding="utf-8-sig", newline="") as fh:  # type: ignore[operator]
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, EOFError, csv.Error) as exc:
        raise DatasetError(f"{path.name}: unreadable ({exc})") from exc
    if not rows or not any(cell.strip() for cell in rows[0]):
        raise DatasetError(f"{path.name}: empty file")
    body = [r for r in rows[1:] if any(cell.strip() for cell in r)]
    if len(body) < 2:
        raise DatasetError(f"{path.name}: no data rows")
    return rows[0], body


def _skeleton_names(index: dict[str, int], giver: str, receiver: str) -> tuple[str, str]:
    """Skeleton names in the header: the file's ids when present, else the first two seen."""
    if any(h.startswith(f"Bone:{giver}:") for h in index) and any(h.startswith(f"Bone:{receiver}:") for h in index):
        return giver, receiver
    seen = list(dict.fromkeys(h.split(":")[1] for h in index if h.startswith("Bone:") and h.count(":") >= 2))
    return (seen[0], seen[1]) if len(seen) >= 2 else (giver, receiver)


def _required_columns(giver: str, receiver: str) -> dict[str, tuple[str, ...]]:
    out: dict[str, tuple[str, ...]] = {}
    for role, pid in (("giver", giver), ("receiver", receiver)):
        out[f"{role}_left"] = C.hand_position(pid, "left")
        out[f"{role}_right"] = C.hand_position(pid, "right")
        out[f"{role}_hip"] = C.bone_position(pid, "Hip")
        out[f"{role}_chest"] = C.bone_position(pid, "Chest")
    out["object"] = C.object_position()
    return out


def _numeric(rows: list[list[str]], col: int) -> NDArray[np.float64]:
    """One column as floats; empty or non-numeric cells become NaN."""
    out = np.full(len(rows), np.nan)
    for i, row in enumerate(rows):
        if col < len(row) and row[col].strip():
            try:
                out[i] = float(row[col])
            except ValueError:
                pass
    return out


def _phase_labels(rows: list[list[str]], index: dict[str, int], name: str, warnings: list[str]) -> NDArray[np.int64]:
    """Giver label, receiver label where the giver's is blank; -1 where both are blank."""
    labels = np.full(len(rows), -1, dtype=np.int64)
    unknown: set[str] = set()
    for column in (C.RECEIVER_PHASE_COLUMN, C.GIVER_PHASE_COLUMN):
        col = index.get(column)
        if col is None:
            continue
        for i, row in enumerate(rows):
            text = row[col].strip().lower() if col < len(row) else ""
            if text in _LABELS:
                labels[i] = _LABELS[text]
            elif text:
                unknown.add(text)
    if unknown:
        warnings.append(f"unknown phase labels {sorted(unknown)} treated as blank")
    if (labels < 0).all():
        raise DatasetError(f"{name}: no phase label in {C.GIVER_PHASE_COLUMN}/{C.RECEIVER_PHASE_COLUMN}")
    return labels


def _handover_spans(labels: NDArray[np.int64], cut: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """Contiguous labelled spans, split where retreat is followed by reach."""
    spans = []
    for start, stop in nan_runs(~cut):
        bounds = [start] + [i for i in range(start + 1, stop) if labels[i - 1] == 2 and labels[i] == 0] + [stop]
        spans += list(zip(bounds[:-1], bounds[1:]))
    return spans
