"""data synth -> train -> eval through the command line, as a user runs them."""

import json

from tests.conftest import run_cli


def test_synth_train_eval_round_trip_with_strict_json(tmp_path):
    dataset, model = tmp_path / "demos", tmp_path / "model.npz"
    synth = run_cli("data", "synth", "--out", str(dataset), "--pairs", "2", "--seed", "11", "--json")
    assert synth.returncode == 0, synth.stderr
    assert json.loads(synth.stdout)["files"] == 20  # 10 objects x 2 pairs, double takes

    train = run_cli("train", "--dataset", str(dataset), "--out", str(model), "--json")
    assert train.returncode == 0, train.stderr
    report = json.loads(train.stdout)
    assert report["held_out_pairs"] and report["train_pairs"] != report["held_out_pairs"]
    assert model.exists() and model.with_suffix(".json").exists()

    evaluation = run_cli("eval", "--dataset", str(dataset), "--model", str(model), "--plots",
                         str(tmp_path / "plots"), "--json")
    assert evaluation.returncode == 0, evaluation.stderr
    result = json.loads(evaluation.stdout)  # strict: NaN would not parse
    assert result["hsmm"]["rmse_m"] < result["baseline"]["rmse_m"]
    assert result["hsmm"]["dtw_m"] < result["baseline"]["dtw_m"]
    assert 0.5 < result["phase_accuracy"] <= 1.0
    assert list((tmp_path / "plots").glob("*.png"))


def test_train_on_a_folder_without_takes_fails_clearly(tmp_path):
    result = run_cli("train", "--dataset", str(tmp_path), "--out", str(tmp_path / "m.npz"))
    assert result.returncode == 2
    assert "no usable demonstration" in result.stderr and "Traceback" not in result.stderr
