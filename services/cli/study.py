"""``handover study plan|run|analyse``: the user study around the cell.

``plan`` writes the counterbalanced trial order (shared/study/plan.py), ``run``
drives a running cell through it (the simulator with ``--await-trials``, or any
cell whose driver honours ``event/trial_request``), ``analyse`` turns Godspeed
answers and trial logs into a report and box plots.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from services.cli.output import json_line
from shared.config import add_config_args, config_from_args


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    study = subparsers.add_parser("study", help="plan, run and analyse a user study (Godspeed, HSMM vs baseline)")
    commands = study.add_subparsers(dest="study_command", required=True, metavar="STEP")

    plan = commands.add_parser("plan", help="participants x conditions x objects in a balanced order, as CSV")
    plan.add_argument("--participants", type=int, required=True, help="how many participants")
    plan.add_argument("--conditions", default="hsmm,baseline", help="comma-separated controllers (hsmm,baseline)")
    plan.add_argument("--objects", default=None, help="comma-separated objects (default: episode.objects)")
    plan.add_argument("--seed", type=int, default=0, help="which labels play which rows of the squares")
    plan.add_argument("--out", type=Path, required=True, help="plan CSV to write")
    plan.add_argument("--json", action="store_true", help="print a summary object on stdout")
    add_config_args(plan, networked=False)
    plan.set_defaults(handler=plan_command)

    run = commands.add_parser("run", help="drive a running cell through participants' planned trials")
    run.add_argument("--plan", type=Path, required=True, help="plan CSV from `study plan`")
    run.add_argument("--participant", action="append", default=None,
                     help="participant id to run (repeatable; default: every one in the plan)")
    run.add_argument("--block", type=int, default=None,
                     help="run only this block (1, 2, ...): one controller, then the questionnaire")
    run.add_argument("--out", type=Path, required=True,
                     help="folder: <participant>/trials.csv, trials.json, trial_NN.mcap")
    run.add_argument("--start-timeout", type=float, default=30.0, help="seconds a trial may wait to start")
    run.add_argument("--end-timeout", type=float, default=60.0, help="seconds a started trial may take")
    run.add_argument("--json", action="store_true", help="print a summary object on stdout")
    add_config_args(run)
    run.set_defaults(handler=run_command)

    analyse = commands.add_parser("analyse", help="Godspeed answers + trial logs -> report.json and box plots")
    analyse.add_argument("--answers", type=Path, required=True, help="Godspeed answers CSV (docs/study.md)")
    analyse.add_argument("--trials", type=Path, nargs="*", default=[], help="trials.csv files from `study run`")
    analyse.add_argument("--conditions", default="hsmm,baseline",
                         help="conditions in order; the first is tested against each other one")
    analyse.add_argument("--out", type=Path, required=True, help="folder for report.json and godspeed.png")
    analyse.add_argument("--json", action="store_true", help="print the report on stdout")
    analyse.set_defaults(handler=analyse_command)


def _names(text: str) -> tuple[str, ...]:
    return tuple(name.strip() for name in text.split(",") if name.strip())


def plan_command(args: argparse.Namespace) -> int:
    from shared.config import section
    from shared.sim.episode import EpisodeConfig
    from shared.objects import get_object
    from shared.study.plan import make_plan, write_plan

    objects = _names(args.objects) if args.objects else section(config_from_args(args), "episode",
                                                                   EpisodeConfig).objects
    for name in objects:
        get_object(name)  # an unknown object fails here, naming the known ones
    plan = make_plan(args.participants, conditions=_names(args.conditions), objects=objects, seed=args.seed)
    write_plan(plan, args.out)
    summary = {"plan": str(args.out), "participants": len(plan.participants), "trials": len(plan.trials),
               "balanced": plan.balanced, "participants_per_cycle": plan.cycle}
    if not plan.balanced:
        print(f"handover: note: {len(plan.participants)} participants do not complete the squares; "
              f"use a multiple of {plan.cycle} for full balance", file=sys.stderr)
    print(json_line(summary) if args.json else f"wrote {len(plan.trials)} trials to {args.out}")
    return 0


def run_command(args: argparse.Namespace) -> int:
    from shared.bus import BusConfig, Node
    from shared.runtime import stop_on_signals
    from shared.study.errors import StudyError
    from shared.study.plan import read_plan
    from shared.study.runner import SERVICE, RunConfig, StudyRunner

    plan = read_plan(args.plan)
    participants = args.participant or list(plan.participants)
    chosen = {p: [t for t in plan.of(p) if args.block is None or t.block == args.block] for p in participants}
    trials = [trial for planned in chosen.values() for trial in planned]
    if not trials:
        raise StudyError(f"no trials in block {args.block} of {', '.join(participants)}")
    config = RunConfig(start_timeout_s=args.start_timeout, end_timeout_s=args.end_timeout)
    with Node(SERVICE, BusConfig.from_tree(config_from_args(args))) as node:
        stop_on_signals(node.stop)
        runner = StudyRunner(node, args.out, config)
        records = []
        for participant in participants:
            records += runner.run(chosen[participant], on_trial=lambda r: None if args.json else print(
                f"{r.trial_id:<8} {r.condition:<9} {r.object:<10} {r.outcome:<10} "
                f"{'' if r.duration_s is None else f'{r.duration_s:.1f} s'}"))
    summary = {"trials": len(records), "planned": len(trials),
               "succeeded": sum(r.outcome == "succeeded" for r in records),
               "logs": [str(args.out / p / "trials.csv") for p in participants]}
    if args.json:
        print(json_line(summary))
    return 0 if len(records) == len(trials) else 1


def analyse_command(args: argparse.Namespace) -> int:
    from shared.study.analysis import analyse_answers, summarise_trials
    from shared.study.godspeed import read_answers
    from shared.study.plots import plot_scales
    from shared.study.trial_log import read_trial_logs

    conditions = _names(args.conditions)
    answers = read_answers(args.answers, conditions=conditions)  # every problem listed before anything is written
    trial_rows = read_trial_logs(args.trials)
    report = {"answers": str(args.answers), "participants": len(set(answers.participants)),
              "scales": analyse_answers(answers, conditions), "trials": summarise_trials(trial_rows)}
    args.out.mkdir(parents=True, exist_ok=True)
    report["plot"] = str(plot_scales(answers, conditions, args.out / "godspeed.png"))
    (args.out / "report.json").write_text(json_line(report) + "\n", encoding="utf-8")
    if args.json:
        print(json_line(report))
    else:
        _print_report(report)
    return 0


def _print_report(report: dict) -> None:
    for scale, entry in report["scales"].items():
        quartiles = "  ".join(f"{c}: {d['median']:.2f} [{d['q1']:.2f}, {d['q3']:.2f}]"
                              for c, d in entry["conditions"].items())
        tests = "  ".join(f"W={t['W']:g} p={t['p']:.3f} r={t['rank_biserial']:.2f}" for t in entry["tests"])
        print(f"{scale:<17} alpha {entry['cronbach_alpha']:.2f}  {quartiles}  {tests}")
    for condition, summary in report["trials"].items():
        print(f"trials {condition}: {summary['succeeded']}/{summary['trials']} succeeded, "
              f"median {summary['duration_s_median']:.1f} s")
    print(f"report: {json.dumps(report['plot'])}")
