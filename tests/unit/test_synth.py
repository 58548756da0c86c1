"""Generator: same layout as the dataset, the labelling rule, real object sizes, determinism."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from shared.data import BIMANUAL_OBJECTS, SynthConfig, load_dataset, write_synthetic_dataset
from shared.data import columns as C
from shared.data.motion import Person, label_phases, simulate_handover


@pytest.fixture(scope="module")
def generated(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("synth")
    write_synthetic_dataset(root, pairs=2, seed=11, config=SynthConfig(objects=("cardboard", "router"), held_out_objects=1))
    return root


def test_layout_has_355_columns_and_dataset_missing_rate(generated: Path) -> None:
    files = sorted(generated.rglob("*_double_*.csv"))
    assert len(files) == 3 and (generated / "participant_anthropomorphic_measurements.csv").is_file()
    rows = list(csv.reader(files[0].open()))
    assert rows[0] == C.all_columns("P07", "P08") and len(rows[0]) == 355
    assert all(len(r) == 355 for r in rows[1:])
    numeric = np.array([r[4:] for r in rows[1:]])
    missing = np.mean(numeric == "")
    assert 0.004 < missing < 0.012
    times = np.array([float(r[3]) for r in rows[1:]])
    assert np.diff(times).mean() == pytest.approx(1 / 120, rel=1e-3)


def test_same_seed_same_files(tmp_path: Path) -> None:
    cfg = SynthConfig(objects=("pot",), repetitions=1)
    a = write_synthetic_dataset(tmp_path / "a", pairs=1, seed=5, config=cfg)
    b = write_synthetic_dataset(tmp_path / "b", pairs=1, seed=5, config=cfg)
    assert [f.read_bytes() for f in a.files] == [f.read_bytes() for f in b.files]


def test_grip_width_is_the_object_width(generated: Path) -> None:
    demos, _ = load_dataset(generated)
    for d in demos:
        holding = d.phase < 2
        width = np.linalg.norm(d.giver_left[holding] - d.giver_right[holding], axis=1)
        assert np.median(width) == pytest.approx(BIMANUAL_OBJECTS[d.object_name].width_m, abs=0.005)


def test_labels_follow_the_dataset_rule_and_receiver_reacts() -> None:
    rng = np.random.default_rng(2)
    m = simulate_handover(rng, Person(1.8, 1.82), Person(1.6, 1.6), BIMANUAL_OBJECTS["laptop"], 120.0)
    g_mid, r_mid = 0.5 * (m.giver_left + m.giver_right), 0.5 * (m.receiver_left + m.receiver_right)
    dist = np.linalg.norm(g_mid - r_mid, axis=1)
    speed = np.linalg.norm(np.gradient(g_mid - r_mid, m.time_s, axis=0), axis=1)
    transfer = m.phase == 1
    assert transfer.sum() > 20
    assert np.all(dist[transfer] <= dist.min() + 0.2) and np.all(speed[transfer] < 0.15)
    np.testing.assert_array_equal(label_phases(m.time_s, g_mid, r_mid), m.phase)
    # The receiver starts moving after the giver and both arrive together.
    moving = lambda x: int(np.argmax(np.linalg.norm(x - x[0], axis=1) > 0.02))  # noqa: E731
    assert moving(r_mid) > moving(g_mid) + 10
    first_transfer = int(np.argmax(transfer))
    assert np.linalg.norm(np.gradient(r_mid, axis=0)[first_transfer]) * 120 < 0.3
    # Speed profile of the giver's reach is bell shaped: single peak in the middle.
    reach_speed = np.linalg.norm(np.gradient(g_mid[m.phase == 0], axis=0), axis=1)
    peak = int(np.argmax(reach_speed))
    assert 0.2 * len(reach_speed) < peak < 0.9 * len(reach_speed)
