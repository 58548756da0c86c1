"""Loader: layout, frame conversion, gaps, labels, and every way a file can be bad."""

from __future__ import annotations

import csv
import gzip
from pathlib import Path

import numpy as np
import pytest

from shared.data import LoadOptions, SynthConfig, WorldFromMotive, load_dataset, load_take, write_synthetic_dataset, yup_to_zup
from shared.data import columns as C
from shared.errors import DatasetError


@pytest.fixture(scope="module")
def dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("demos")
    write_synthetic_dataset(root, pairs=1, seed=3, config=SynthConfig(objects=("pot", "laptop"), single_objects=("mug",)))
    return root


def _take(root: Path, obj: str = "pot") -> Path:
    return root / "P07_P08" / "OptiTrack_Global_Frame" / f"P07_P08_double_{obj}.csv"


def _read(path: Path) -> tuple[list[str], list[list[str]]]:
    rows = list(csv.reader(path.open()))
    return rows[0], rows[1:]


def _write(path: Path, header: list[str], rows: list[list[str]]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows([header, *rows])
    return path


def _copy_into_layout(tmp: Path, header: list[str], rows: list[list[str]], name: str = "P07_P08_double_pot.csv") -> Path:
    return _write(tmp / "P07_P08" / "OptiTrack_Global_Frame" / name, header, rows)


def test_yup_to_zup_known_point() -> None:
    np.testing.assert_allclose(yup_to_zup(np.array([1.0, 2.0, 3.0])), [1.0, -3.0, 2.0])


@pytest.mark.parametrize("giver_x", [-0.6, 0.6])
def test_world_frame_puts_giver_at_origin_and_receiver_on_plus_x(giver_x: float) -> None:
    giver_torso, receiver_torso = np.array([giver_x, 1.1, 0.3]), np.array([-giver_x, 1.2, 0.3])
    frame = WorldFromMotive.from_torsos(giver_torso, receiver_torso)
    np.testing.assert_allclose(frame.apply(giver_torso), [0.0, 0.0, 1.1], atol=1e-12)
    np.testing.assert_allclose(frame.apply(receiver_torso), [1.2, 0.0, 1.2], atol=1e-12)
    point = np.array([0.3, 0.5, -0.2])
    np.testing.assert_allclose(frame.inverse(frame.apply(point)), point, atol=1e-12)


def test_folder_load_uses_double_ignores_single(dataset: Path) -> None:
    demos, summary = load_dataset(dataset)
    assert len(demos) == 4  # 2 objects x 2 repetitions, split out of 2 takes
    assert {d.object_name for d in demos} == {"pot", "laptop"}
    assert [Path(r.path).name for r in summary.ignored] == ["P07_P08_single_mug.csv"]
    assert "single" in summary.ignored[0].reason and not summary.skipped
    for d in demos:
        assert set(np.unique(d.phase)) == {0, 1, 2} and np.all(np.diff(d.phase) >= 0)
        assert d.rate_hz == pytest.approx(120.0, rel=1e-3) and d.giver_height_m is not None
        # Robot world frame: receiver in front (+x), hands above the floor, giver near origin.
        assert np.mean(d.receiver_left[:, 0]) > np.mean(d.giver_left[:, 0]) + 0.2
        assert 0.6 < d.giver_left[0, 2] < 1.3 and abs(d.giver_left[0, 0]) < 0.5
        # Giver's left hand is on +y, facing the receiver's right hand.
        assert np.mean(d.giver_left[:, 1]) > np.mean(d.giver_right[:, 1])
        assert np.mean(d.receiver_right[:, 1]) > np.mean(d.receiver_left[:, 1])


def test_reordered_and_extra_columns_load_identically(dataset: Path, tmp_path: Path) -> None:
    header, rows = _read(_take(dataset))
    order = np.random.default_rng(0).permutation(len(header))
    new_header = [header[i] for i in order] + ["Extra:Column"]
    new_rows = [[row[i] for i in order] + ["42"] for row in rows]
    shuffled = _copy_into_layout(tmp_path, new_header, new_rows)
    original, _ = load_take(_take(dataset))
    again, _ = load_take(shuffled)
    assert len(original) == len(again)
    for a, b in zip(original, again):
        np.testing.assert_allclose(a.giver_left, b.giver_left)
        np.testing.assert_allclose(a.object, b.object)
        np.testing.assert_array_equal(a.phase, b.phase)


def _blank(rows: list[list[str]], header: list[str], names: tuple[str, ...], start: int, length: int) -> None:
    for name in names:
        col = header.index(name)
        for row in rows[start : start + length]:
            row[col] = ""


def test_short_gap_is_interpolated_long_gap_reported_or_skipped(dataset: Path, tmp_path: Path) -> None:
    header, rows = _read(_take(dataset))
    hand = C.hand_position("P07", "left")
    _blank(rows, header, hand, 100, 12)  # 0.1 s
    path = _copy_into_layout(tmp_path / "short", header, rows)
    demos, warnings = load_take(path)
    assert not any("giver_left" in w for w in warnings)
    assert np.all(np.isfinite(demos[0].giver_left))
    _blank(rows, header, hand, 150, 60)  # 0.5 s
    path = _copy_into_layout(tmp_path / "long", header, rows)
    _, warnings = load_take(path)
    assert any("giver_left" in w and "longer than 0.25 s" in w for w in warnings)
    with pytest.raises(DatasetError, match="giver_left"):
        load_take(path, options=LoadOptions(long_gaps="skip"))
    _, summary = load_dataset(tmp_path / "long", options=LoadOptions(long_gaps="skip"))
    assert "giver_left" in summary.skipped[0].reason


def test_blank_labels_are_filled_and_receiver_column_is_the_fallback(dataset: Path, tmp_path: Path) -> None:
    header, rows = _read(_take(dataset))
    giver_col, receiver_col = header.index("Giver"), header.index("Receiver")
    for row in rows[40:50]:
        row[giver_col] = row[receiver_col] = ""
    for row in rows[:400]:
        row[giver_col] = ""  # the receiver's labels must carry these frames
    demos, _ = load_take(_copy_into_layout(tmp_path, header, rows))
    reference, _ = load_take(_take(dataset))
    np.testing.assert_array_equal(demos[0].phase[:50], reference[0].phase[:50])


def test_missing_columns_named_in_error_and_skip_reason(dataset: Path, tmp_path: Path) -> None:
    header, rows = _read(_take(dataset))
    drop = {header.index(n) for n in C.hand_position("P08", "right")} | {header.index("Time")}
    keep = [i for i in range(len(header)) if i not in drop]
    path = _copy_into_layout(tmp_path, [header[i] for i in keep], [[r[i] for i in keep] for r in rows])
    with pytest.raises(DatasetError, match=r"missing columns .*Bone:P08:RHand:Position:X.*") as err:
        load_take(path)
    assert "Time" in str(err.value)
    _, summary = load_dataset(tmp_path)
    assert len(summary.skipped) == 1 and "RHand" in summary.skipped[0].reason


def test_empty_unreadable_and_misnamed_files_are_skipped_with_reasons(tmp_path: Path) -> None:
    folder = tmp_path / "P07_P08" / "OptiTrack_Global_Frame"
    folder.mkdir(parents=True)
    (folder / "P07_P08_double_pot.csv").write_text("")
    (folder / "P07_P08_double_bag.csv.gz").write_bytes(b"not gzip at all")
    (folder / "notes.csv").write_text("a,b\n1,2\n")
    demos, summary = load_dataset(tmp_path)
    reasons = {Path(r.path).name: r.reason for r in summary.skipped}
    assert demos == []
    assert "empty" in reasons["P07_P08_double_pot.csv"]
    assert "unreadable" in reasons["P07_P08_double_bag.csv.gz"]
    assert "name" in reasons["notes.csv"]
    with pytest.raises(DatasetError, match="does not exist"):
        load_dataset(tmp_path / "nowhere")


def test_gzip_take_reads_like_plain(dataset: Path, tmp_path: Path) -> None:
    gz = tmp_path / "P07_P08" / "OptiTrack_Global_Frame" / "P07_P08_double_pot.csv.gz"
    gz.parent.mkdir(parents=True)
    gz.write_bytes(gzip.compress(_take(dataset).read_bytes()))
    a, _ = load_take(_take(dataset))
    b, _ = load_take(gz)
    np.testing.assert_allclose(a[0].receiver_right, b[0].receiver_right)


def test_a_single_take_finds_its_datasets_measurements(dataset: Path, tmp_path: Path) -> None:
    from shared.data.dataset import load_measurements, measurements_near

    measured = load_measurements(dataset / "participant_anthropomorphic_measurements.csv")
    assert measurements_near(_take(dataset)) == measured  # two folders above OptiTrack_Global_Frame
    header, rows = _read(_take(dataset))
    alone = _write(tmp_path / "P07_P08_double_pot.csv", header, rows)
    assert measurements_near(alone) == {}  # a take on its own: nobody's stature is known
    from services.mocap.sources import first_handover

    assert first_handover(_take(dataset)).receiver_height_m == measured["P08"].height_m
    assert first_handover(alone).receiver_height_m is None
