"""Training on the shipped set, the model file, the planner, and the held-out comparison."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from shared.data import load_dataset
from shared.errors import ModelError
from shared.learning import load_model
from shared.learning.evaluation import evaluate, evaluate_model, rollout
from shared.learning.model import MODEL_VERSION
from shared.learning.training import train
from shared.planning import HsmmPlanner, PlannerInput

DEMOS = Path(__file__).resolve().parents[2] / "data" / "demos"


@pytest.fixture(scope="module")
def trained(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("model") / "m.npz"
    return train(DEMOS, out), out


def test_train_writes_model_and_card(trained) -> None:  # type: ignore[no-untyped-def]
    report, path = trained
    assert report.train_pairs == ("P07_P08",) and report.n_demonstrations == 20
    assert set(report.held_out_pairs) == {"P09_P10", "P11_P12"}
    card = json.loads(path.with_suffix(".json").read_text())
    assert card["features"]["input_dim"] == 15 and card["features"]["inputs"] == ["receiver_pos", "receiver_vel", "distances"]
    assert card["data"]["train_pairs"] == ["P07_P08"] and card["rate_hz"] == 30.0
    assert report.train_phase_accuracy > 0.85
    model = load_model(path)
    assert model.card["data"]["held_out_pairs"] == card["data"]["held_out_pairs"]
    assert model.hsmm.dim == 21 and model.phase_of_state.tolist() == [0] * 4 + [1] * 4 + [2] * 4
    assert card["states"][:2] == ["reach.1", "reach.2"]
    # a phase lasts as long as its sub-states together: reach and retreat ~1 s, transfer well above 0.2 s
    per_phase_s = np.bincount(model.phase_of_state, weights=model.hsmm.duration_mean_s)
    assert np.all(per_phase_s > 0.5), per_phase_s


def test_hsmm_beats_baseline_on_held_out_pairs(trained, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    _, path = trained
    result = evaluate(DEMOS, path, out_dir=tmp_path, max_plots=1)
    assert result["pairs"] == ["P09_P10", "P11_P12"]
    # Measured on the shipped set: HSMM 0.065 m RMSE vs baseline 0.186
    # (the baseline goes home once the human giver has let go, as the service's does).
    assert result["hsmm"]["rmse_m"] <= 0.5 * result["baseline"]["rmse_m"]
    assert result["hsmm"]["dtw_m"] <= 0.5 * result["baseline"]["dtw_m"]
    assert result["phase_accuracy"] > 0.8
    assert Path(result["plots"][0]).stat().st_size > 10_000


def test_hsmm_arrives_where_the_human_giver_hands_over(trained) -> None:  # type: ignore[no-untyped-def]
    """Issue 9's offline targets on the shipped held-out pairs: the hand centre comes within
    5 cm of the human giver's transfer point in >= 90 % of handovers, at that giver's height
    (median error <= 5 cm), with RMSE at most half the baseline's; per pair as well."""
    _, path = trained
    result = evaluate(DEMOS, path)
    hsmm = result["hsmm"]
    assert hsmm["arrival_rate"] >= 0.9, hsmm
    assert hsmm["transfer_height_error_m"] <= 0.05, hsmm
    assert hsmm["rmse_m"] <= 0.5 * result["baseline"]["rmse_m"]
    assert set(result["per_pair"]) == {"P09_P10", "P11_P12"}
    for pair in result["per_pair"].values():
        assert pair["hsmm"]["n_demonstrations"] == 4 and pair["hsmm"]["arrival_rate"] >= 0.75


def test_transfer_coupling_is_what_makes_it_arrive(trained) -> None:  # type: ignore[no-untyped-def]
    """Without the coupling and the meeting point (which steers toward the receiver's side and
    height as the gap closes) the same model reaches open loop and misses most transfer points."""
    _, path = trained
    model = load_model(path)
    demos, _ = load_dataset(DEMOS, pairs=("P09_P10", "P11_P12"))
    from shared.data import resample
    from shared.learning.evaluation import ARRIVAL_TOLERANCE_M, transfer_point

    def arrived(planner: HsmmPlanner) -> float:
        hits = []
        for demo in (resample(d, model.rate_hz) for d in demos):
            pos = rollout(planner, demo).positions
            centre = 0.5 * (pos[:, :3] + pos[:, 3:])
            hits.append(np.linalg.norm(centre - transfer_point(demo), axis=1).min() <= ARRIVAL_TOLERANCE_M)
        return float(np.mean(hits))

    assert arrived(HsmmPlanner(model)) >= 0.9
    assert arrived(HsmmPlanner(model, transfer_coupling_s=None, meeting_height=False)) <= 0.5


def test_planner_at_another_rate_and_with_missing_data(trained) -> None:  # type: ignore[no-untyped-def]
    _, path = trained
    model = load_model(path)
    demos, _ = load_dataset(DEMOS, pairs=("P09_P10",))
    res30 = evaluate_model(model, demos[:2])
    fast = HsmmPlanner(model, rate_hz=60.0)
    from shared.data import resample

    run = rollout(fast, resample(demos[0], 60.0))
    assert run.phase.argmax(axis=1)[-1] == 2  # ends in retreat at twice the training rate
    assert res30["hsmm"]["rmse_m"] < 0.15
    planner = HsmmPlanner(model)
    size = planner.state_bytes
    left, right = np.array([0.2, 0.2, 1.0]), np.array([0.2, -0.2, 1.0])
    before = planner.step(PlannerInput(0.0, [np.nan] * 3, [1.0, 0.2, 1.0], left, right))
    np.testing.assert_allclose(before.left, left)  # nothing seen yet for one hand: hold still
    out = planner.step(PlannerInput(0.0, [1.0, -0.2, 1.0], [1.0, 0.2, 1.0], left, right, None))
    out2 = planner.step(PlannerInput(0.1, [np.nan] * 3, [np.nan] * 3, [np.nan] * 3, [np.nan] * 3, [np.nan] * 3))
    assert np.all(np.isfinite(out2.left)) and np.isclose(out2.phase.sum(), 1.0)
    assert np.linalg.norm(out2.left - out.left) < 0.1 and planner.state_bytes == size


def test_load_model_errors(tmp_path: Path, trained) -> None:  # type: ignore[no-untyped-def]
    _, path = trained
    with pytest.raises(ModelError, match="not found"):
        load_model(tmp_path / "absent.npz")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"garbage")
    with pytest.raises(ModelError, match="not a readable"):
        load_model(bad)
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(str(arrays["meta_json"]))
    meta["version"] = 99
    np.savez(tmp_path / "v99.npz", **{**arrays, "meta_json": np.array(json.dumps(meta))})
    with pytest.raises(ModelError, match="v99"):
        load_model(tmp_path / "v99.npz")
    np.savez(tmp_path / "short.npz", **{k: v for k, v in arrays.items() if k != "covs"})
    with pytest.raises(ModelError, match="covs"):
        load_model(tmp_path / "short.npz")
    meta["version"], meta["layout"]["inputs"] = MODEL_VERSION, ["receiver_pos"]
    np.savez(tmp_path / "layout.npz", **{**arrays, "meta_json": np.array(json.dumps(meta))})
    with pytest.raises(ModelError, match="does not match layout"):
        load_model(tmp_path / "layout.npz")
    meta["layout"]["inputs"] = ["receiver_pos", "receiver_vel", "distances"]
    np.savez(tmp_path / "v3.npz", **{**{k: v for k, v in arrays.items() if k != "meeting_height"},
                                     "meta_json": np.array(json.dumps(meta))})
    with pytest.raises(ModelError, match="meeting_height"):
        load_model(tmp_path / "v3.npz")
    np.savez(tmp_path / "tall.npz", **{**arrays, "meeting_height": np.array([0.29, 3.0]), "meta_json": np.array(json.dumps(meta))})
    with pytest.raises(ModelError, match="giver stature"):
        load_model(tmp_path / "tall.npz")
    np.savez(tmp_path / "none.npz", **{**arrays, "meeting_height": np.array([np.nan, np.nan]),
                                       "meta_json": np.array(json.dumps(meta))})
    assert load_model(tmp_path / "none.npz").meeting_height is None  # a dataset without statures


def test_shipped_default_model_loads() -> None:
    model = load_model(DEMOS.parents[1] / "models" / "hsmm" / "default.npz")
    assert model.card["data"]["train_pairs"] == ["P07_P08"]


def _held_out_peak_speed(model, planner_of=HsmmPlanner) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """Median over the held-out takes of the rollout's and the human giver's peak hand speed
    while holding (the likeness definition)."""
    import dataclasses

    from shared.data import resample
    from shared.learning.likeness import HandoverTrack, peak_speed_mps

    demos, _ = load_dataset(DEMOS, pairs=("P09_P10", "P11_P12"))
    robot, human = [], []
    for demo in (resample(d, model.rate_hz) for d in demos):
        pos = rollout(planner_of(model), demo).positions
        track = HandoverTrack.from_demonstration(demo)
        human.append(peak_speed_mps(track))
        robot.append(peak_speed_mps(dataclasses.replace(track, giver_left=pos[:, :3], giver_right=pos[:, 3:])))
    return float(np.median(robot)), float(np.median(human))


def test_sub_states_give_the_reach_a_human_peak_speed(trained, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """One state per phase moves at about the reach's mean speed (peak 0.40 vs the humans'
    0.50 m/s on the held-out takes); four sub-states per phase learn the bell shape."""
    from shared.learning.training import TrainConfig

    _, path = trained
    robot, human = _held_out_peak_speed(load_model(path))
    one = train(DEMOS, tmp_path / "one.npz", TrainConfig(substates_per_phase=1))
    robot_one, _ = _held_out_peak_speed(load_model(one.model_path))
    assert 0.9 * human <= robot <= 1.1 * human, (robot, human)
    assert robot_one < 0.85 * human, (robot_one, human)
    assert load_model(one.model_path).phase_of_state.tolist() == [0, 1, 2]


def test_tcp_hands_are_seen_where_a_persons_hand_markers_would_be(trained) -> None:  # type: ignore[no-untyped-def]
    """A robot whose TCPs hold the object where a person's hands held it (markers + the
    model's holding offset) gets the plan the person's markers get, shifted by that offset."""
    _, path = trained
    model = load_model(path)
    assert 0.03 < model.holding_offset_m[0] < 0.12  # markers sit behind the object
    demo = load_dataset(DEMOS, pairs=("P09_P10",))[0][0]
    from shared.data import resample

    demo = resample(demo, model.rate_hz)
    shift = model.holding_offset_m
    markers, tcps = HsmmPlanner(model), HsmmPlanner(model, tcp_hands=True)
    left, right = demo.giver_left[0], demo.giver_right[0]
    for t in range(len(demo)):
        holds = bool(demo.phase[t] != 2)
        a = markers.step(PlannerInput(0.0, demo.receiver_left[t], demo.receiver_right[t], left, right, demo.object[t],
                                      robot_holds=holds))
        b = tcps.step(PlannerInput(0.0, demo.receiver_left[t], demo.receiver_right[t], left + shift, right + shift,
                                   demo.object[t], robot_holds=holds))
        np.testing.assert_allclose(b.left, a.left + shift, atol=1e-9)
        np.testing.assert_allclose(b.phase, a.phase, atol=1e-12)
        left, right = a.left, a.right


def _kinematic_handover(model, stature_m: float, *, meeting_height: bool = True) -> float:  # type: ignore[no-untyped-def]
    """The hsmm planner against the synthetic receiver of this stature, with arms that go
    exactly where planned and an object between them: the hands' height when the receiver
    takes hold. The receiver reaches for the object wherever it is held, as in the sim."""
    from shared.mocap.receiver import ReactiveReceiver
    from shared.mocap.receiver_params import ReceiverParams
    from shared.mocap.source import ObjectObservation, Phase

    receiver = ReactiveReceiver(ReceiverParams(height_m=stature_m, variability=0.0, seed=1))
    planner = HsmmPlanner(model, rate_hz=120.0, tcp_hands=True, meeting_height=meeting_height)
    left, right = np.array([0.29, 0.15, 1.0]), np.array([0.29, -0.15, 1.0])  # the sim's holding posture
    for k in range(120 * 8):
        centre = 0.5 * (left + right)
        frame = receiver.next_frame(k / 120.0, scene=ObjectObservation(centre, half_width_m=0.15, half_depth_m=0.105))
        if receiver.phase is Phase.TRANSFER:
            return float(centre[2])
        out = planner.step(PlannerInput(k / 120.0, frame.left, frame.right, left, right, centre,
                                        contact_x_m=0.15, receiver_height_m=stature_m))
        left, right = out.left, out.right
    raise AssertionError(f"the {stature_m} m receiver never took hold")


def test_the_robot_hands_over_at_the_height_people_of_these_statures_meet(trained) -> None:  # type: ignore[no-untyped-def]
    """Trained on one pair, GMR lifts the object by that pair's amount whoever the receiver
    is; with the learnt share of the two statures the planner meets a 1.55 m and a 1.95 m
    receiver where the training giver would (data/demos: ratio 0.294, giver 1.82 m)."""
    _, path = trained
    model = load_model(path)
    ratio, giver_m = model.meeting_height
    assert 0.27 < ratio < 0.32 and giver_m == pytest.approx(1.82)
    heights = {h: _kinematic_handover(model, h) for h in (1.55, 1.95)}
    for stature_m, height_m in heights.items():
        assert height_m == pytest.approx(model.meeting_height_m(stature_m), abs=0.03), heights
    unsteered = {h: _kinematic_handover(model, h, meeting_height=False) for h in (1.55, 1.95)}
    assert heights[1.95] - heights[1.55] > 0.08 > 0.04 > abs(unsteered[1.95] - unsteered[1.55]), (heights, unsteered)


def test_sub_state_labels_split_each_labelled_run_in_time() -> None:
    from shared.learning.fitting import split_phases
    from shared.learning.training import TrainConfig

    labels = np.array([0, 0, 0, 0, 1, 1, 2, 2, 2, 2, 2, 2])
    assert split_phases(labels, 2).tolist() == [0, 0, 1, 1, 2, 3, 4, 4, 4, 5, 5, 5]
    assert split_phases(labels, 1).tolist() == labels.tolist()
    with pytest.raises(ModelError, match="per_phase"):
        split_phases(labels, 0)
    with pytest.raises(ValueError, match="substates_per_phase"):
        TrainConfig(substates_per_phase=0)


def test_a_model_whose_states_leave_a_phase_out_is_refused(trained) -> None:  # type: ignore[no-untyped-def]
    import dataclasses

    _, path = trained
    model = load_model(path)
    np.testing.assert_allclose(model.phase_probabilities(np.full(12, 1 / 12)), [1 / 3] * 3)
    with pytest.raises(ModelError, match="phase_of_state"):
        dataclasses.replace(model, phase_of_state=np.array([0] * 8 + [2] * 4))  # no transfer state
    with pytest.raises(ModelError, match="phase_of_state"):
        dataclasses.replace(model, phase_of_state=np.arange(3))  # 3 owners for 12 states
