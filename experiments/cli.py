"""`rosco experiment NAME ... -o FOLDER`: long runs of the launched set that write a report."""
from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from rosco.cli import interrupt_on_sigterm
from rosco.errors import UserError


def register(subparsers: argparse._SubParsersAction) -> None:
    experiment = subparsers.add_parser("experiment", help="run an experiment and write its report")
    commands = experiment.add_subparsers(dest="experiment", metavar="NAME", required=True)
    learn = commands.add_parser(
        "learn", help="behavior pairs learned from scratch, then tried from random start poses (tables 9-12)",
        description="Trains each pair's actions until their stop rule fires, and a random-sampling twin of "
                    "each with as many labels; then runs trials from seeded start poses with three arms "
                    "(learned, random sampling, no learning). Run it again with the same -o to go on after "
                    "an interruption.")
    from experiments.pairs import PAIRS
    learn.add_argument("--pairs", default="living_light", metavar="P,Q",
                       help=f"comma-separated, of: {', '.join(PAIRS)} (default: living_light)")
    learn.add_argument("--trials", type=int, default=10, help="trials per action (default 10)")
    learn.add_argument("--budget", type=int, default=100, help="labels per action at most (default 100)")
    learn.add_argument("--seed", type=int, default=0, help="start poses and the LCM port (default 0)")
    learn.add_argument("--seed-error", type=float, default=2.0, metavar="CM",
                       help="the user's rough point: σ per axis on the surface, from the deployment's (default 2)")
    learn.add_argument("--rtf", default="max", help="the simulator's real-time factor (default max)")
    learn.add_argument("--no-random-baseline", action="store_true",
                       help="skip the random-sampling twins (halves the training time)")
    learn.add_argument("-o", "--output", type=Path, required=True, metavar="FOLDER",
                       help="the report's folder; its .work/ holds the learner store and the state")
    learn.set_defaults(func=run_learn)


def stop_on_signals() -> None:
    """SIGINT, even where a shell started us in the background with it ignored, ends the
    experiment as Ctrl-C does (SIGTERM does so for every command): its launched set is stopped
    on the way out, its state kept. (On 2026-12-20 an interrupted experiment left its set running.)"""
    interrupt_on_sigterm()
    signal.signal(signal.SIGINT, signal.default_int_handler)


def run_learn(args: argparse.Namespace) -> int:
    from experiments.learn import ARMS, Experiment, Settings
    from experiments.learn_report import write_report

    pairs = [p.strip() for p in args.pairs.split(",") if p.strip()]
    if not pairs:
        raise UserError("--pairs: name at least one pair")
    settings = Settings(pairs, args.trials, args.budget, args.seed,
                        tuple(a for a in ARMS if a != "random" or not args.no_random_baseline),
                        random_baseline=not args.no_random_baseline, seed_error_cm=args.seed_error, rtf=args.rtf)
    experiment = Experiment(settings, args.output, say=lambda text: print(text, file=sys.stderr, flush=True))
    stop_on_signals()
    store = experiment.home / "learning"
    state = experiment.run(on_step=lambda state: write_report(state, args.output, store))
    summary = write_report(state, args.output, store)
    print(f"wrote {args.output}/README.md: first try {summary['first_try_success']}, within 2 "
          f"{summary['within_2_tries']}, no learning {summary['baseline_first_try_success']}, median examples "
          f"{summary['median_examples']}")
    return 0
