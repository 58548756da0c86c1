"""``data synth``, ``train`` and ``eval``: demonstrations in, a model and its measured quality out."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from services.cli.output import json_line


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    data = subparsers.add_parser("data", help="demonstration data tools")
    data_commands = data.add_subparsers(dest="data_command", required=True, metavar="TOOL")
    synth = data_commands.add_parser(
        "synth", help="write synthetic demonstrations in the published dataset's CSV layout"
    )
    synth.add_argument("--out", type=Path, required=True, help="dataset folder to create")
    synth.add_argument("--pairs", type=_positive_int, default=3, help="giver/receiver pairs")
    synth.add_argument("--seed", type=int, default=0, help="random seed (same seed, same files)")
    synth.add_argument("--compress", action="store_true", help="write .csv.gz (the loader reads both)")
    synth.add_argument("--json", action="store_true", help="one JSON object on stdout")
    synth.set_defaults(handler=synth_command)

    train = subparsers.add_parser("train", help="fit the HSMM on a dataset folder")
    train.add_argument("--dataset", type=Path, required=True, help="folder of Pab_Pcd/OptiTrack_Global_Frame/*.csv")
    train.add_argument("--out", type=Path, required=True, help="model file (.npz); the card goes next to it (.json)")
    train.add_argument("--pairs", default=None, help="comma-separated pairs to train on (default: the largest pair)")
    train.add_argument("--substates", type=_positive_int, default=None,
                       help="HSMM states per labelled phase (default 4: the reach's bell-shaped speed needs several)")
    train.add_argument("--json", action="store_true", help="one JSON object on stdout")
    train.set_defaults(handler=train_command)

    evaluate = subparsers.add_parser("eval", help="HSMM vs baseline against the human giver on held-out pairs")
    evaluate.add_argument("--dataset", type=Path, required=True)
    evaluate.add_argument("--model", type=Path, required=True)
    evaluate.add_argument("--plots", type=Path, default=None, help="folder for PNG plots")
    evaluate.add_argument("--json", action="store_true", help="one JSON object on stdout")
    evaluate.set_defaults(handler=eval_command)


class _Progress:
    """A tqdm bar on stderr driven by (fraction, label) callbacks."""

    def __init__(self, description: str, total: int = 100) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=total, desc=description, file=sys.stderr, unit="%" if total == 100 else " files")

    def fraction(self, label: str, value: float) -> None:
        self._bar.set_postfix_str(label)
        self._bar.update(round(value * 100) - self._bar.n)

    def count(self, done: int, total: int, name: str) -> None:
        self._bar.total = total
        self._bar.set_postfix_str(name)
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        self._bar.close()


def synth_command(args: argparse.Namespace) -> int:
    from shared.data import SynthConfig, write_synthetic_dataset

    progress = _Progress("synth", total=1)
    try:
        report = write_synthetic_dataset(
            args.out, pairs=args.pairs, seed=args.seed, config=SynthConfig(compress=args.compress),
            progress=progress.count,
        )
    finally:
        progress.close()
    result = {"out": str(args.out), "files": len(report.files), "handovers": report.handovers,
              "bytes": report.bytes_written}
    print(json.dumps(result) if args.json else
          f"wrote {result['files']} files ({result['handovers']} handovers, {report.bytes_written / 1e6:.1f} MB) under {args.out}")
    return 0


def train_command(args: argparse.Namespace) -> int:
    from shared.learning.training import TrainConfig, train

    config = TrainConfig(train_pairs=tuple(args.pairs.split(",")) if args.pairs else None,
                         **({} if args.substates is None else {"substates_per_phase": args.substates}))
    progress = _Progress("train")
    try:
        report = train(args.dataset, args.out, config, progress=lambda stage, value: progress.fraction(stage, value))
    finally:
        progress.close()
    print(report.summary.describe(), file=sys.stderr)
    result = {
        "model": str(report.model_path), "card": str(report.card_path),
        "train_pairs": list(report.train_pairs), "held_out_pairs": list(report.held_out_pairs),
        "demonstrations": report.n_demonstrations,
        "log_likelihood_per_frame": report.log_likelihood_per_frame,
        "train_phase_accuracy": report.train_phase_accuracy, "training_time_s": report.training_time_s,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"trained on {', '.join(report.train_pairs)} ({report.n_demonstrations} handovers) in "
              f"{report.training_time_s:.1f} s; phase accuracy {report.train_phase_accuracy:.2f}; "
              f"wrote {report.model_path} and {report.card_path}")
    return 0


def eval_command(args: argparse.Namespace) -> int:
    from shared.learning.evaluation import evaluate

    result = evaluate(args.dataset, args.model, out_dir=args.plots)
    if args.json:
        print(json_line(result))
        return 0
    print(f"{'controller':<10} {'RMSE [m]':>10} {'DTW [m]':>10}")
    for controller in ("hsmm", "baseline"):
        metrics = result[controller]
        print(f"{controller:<10} {metrics['rmse_m']:>10.3f} {metrics['dtw_m']:>10.3f}")
    print(f"phase accuracy {result['phase_accuracy']:.2f}")
    if args.plots:
        print(f"plots in {args.plots}")
    return 0
