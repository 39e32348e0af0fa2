"""`rosco learn`: what the learner knows of a home's actions, and where it thinks they succeed.

The sub-commands `_offline_commands` adds read the home's learner store directly and need no
running process: `status`, `show` (the success region over a scan), `tune` (a grid search whose
result the learner uses from its next retrain) and `export`. The commands that talk to the
learner process over LCM (init, practice, run) are app.learn_live's.

`learning.report` is imported by the handlers, not here: `rosco --help` loads every command's
module, and the report pulls in scikit-learn (about 2 s).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

from app.learn_live import live_commands
from learning.store import check_action, open_store
from rosco.errors import UserError

if TYPE_CHECKING:
    from learning.report import ActionSummary


def register(subparsers: argparse._SubParsersAction) -> None:
    learn = subparsers.add_parser(
        "learn", help="the learner: what it has learned, where it succeeds, tuning and export",
        description="What the learner knows of the actions of a home (its store under $ROSCO_HOME/learning).")
    learn.set_defaults(func=lambda args: _no_subcommand(learn))
    commands = learn.add_subparsers(dest="learn_command", metavar="SUBCOMMAND")
    _offline_commands(commands)
    live_commands(commands)


def _offline_commands(commands: argparse._SubParsersAction) -> None:
    """The sub-commands that only read (or, for tune, add a record to) the home's store."""
    status = commands.add_parser("status", help="every action in a table, or one in detail")
    status.add_argument("action", nargs="?", metavar="ACTION", help="show this action in detail")
    _home_option(status)
    status.add_argument("--json", action="store_true", help="print JSON instead of text")
    status.set_defaults(func=run_status)

    show = commands.add_parser("show", help="draw the predicted success region over a scan (PNG)")
    show.add_argument("action", metavar="ACTION")
    show.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.png")
    show.add_argument("--scan", type=int, metavar="N", help="the scan to draw (default: the latest with pixels)")
    _home_option(show)
    show.set_defaults(func=run_show)

    tune = commands.add_parser("tune", help="grid-search the classifier's gamma and C on the labels so far")
    tune.add_argument("action", metavar="ACTION")
    tune.add_argument("--gammas", type=_numbers, metavar="G,G,...",
                      help="the RBF widths to try (default: 9 from 0.001 to 10, log-spaced)")
    tune.add_argument("--costs", type=_numbers, metavar="C,C,...",
                      help="the costs C to try (default: 11 from 0.01 to 1000, log-spaced)")
    _home_option(tune)
    tune.set_defaults(func=run_tune)

    export = commands.add_parser("export", help="write labels.csv, history.csv, summary.json and overlay.png")
    export.add_argument("action", metavar="ACTION")
    export.add_argument("-o", "--output", type=Path, required=True, metavar="DIR", help="folder (made if missing)")
    _home_option(export)
    export.set_defaults(func=run_export)


def _home_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--home", default="default", help="the home whose learner store to read (default: default)")


def _numbers(text: str) -> tuple[float, ...]:
    """A comma-separated grid of numbers above 0, e.g. 0.01,0.1,1."""
    try:
        values = tuple(float(part) for part in text.split(","))
    except ValueError:
        values = ()
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} is not a list of numbers above 0, e.g. 0.01,0.1,1")
    return values


def _no_subcommand(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def run_status(args: argparse.Namespace) -> int:
    from learning.report import summarize

    with open_store(args.home) as store:
        if args.action is not None:
            check_action(store, args.action)
        names = [args.action] if args.action is not None else [a.name for a in store.actions()]
        summaries = [summarize(store, name) for name in names]
    if args.json:
        found = [s.to_json() for s in summaries]
        print(json.dumps(found[0] if args.action is not None else found, indent=2))
    elif args.action is not None:
        print("\n".join(detail_lines(summaries[0])))
    elif not summaries:
        print(f"home '{args.home}' has no learning actions yet")
    else:
        print("\n".join(table_lines(summaries)))
    return 0


def _classifier_text(summary: ActionSummary) -> str:
    if summary.classifier_version is None:
        return "none yet"
    hyper = summary.hyperparameters or {}     # the store refuses a record without gamma and C
    return f"v{summary.classifier_version} (gamma {hyper['gamma']:.3g}, C {hyper['C']:.3g})"


def _state_text(summary: ActionSummary) -> str:
    if summary.stop_reason is not None:
        return f"stopped: {summary.stop_reason}"
    return "going on" if summary.labels else "no labels yet"


def table_lines(summaries: list[ActionSummary]) -> list[str]:
    """One row per action; the state (a stop reason can be long) last."""
    rows = [("ACTION", "DEPLOYMENT", "LABELS", "+", "-", "SCANS", "CLASSIFIER", "MARGIN", "POSES", "STATE")]
    for s in summaries:
        finished = sum(p.finished is not None for p in s.practice_poses)
        rows.append((s.action, s.deployment, str(s.labels), str(s.successes), str(s.failures), str(s.scans),
                     _classifier_text(s), "-" if s.margin is None else str(s.margin),
                     f"{finished}/{len(s.practice_poses)} done", _state_text(s)))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]) - 1)]
    return ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)) + "  " + row[-1] for row in rows]


def _count(n: int, one: str, many: str = "") -> str:
    return f"{n} {one if n == 1 else many or one + 's'}"


def detail_lines(s: ActionSummary) -> list[str]:
    params = f" {json.dumps(s.verification_params, sort_keys=True)}" if s.verification_params else ""
    trained = f", trained on {s.trained_on_labels} labels" if s.trained_on_labels is not None else ""
    lines = [f"{s.action} (home {s.home})",
             f"  deployment:    {s.deployment} (behavior {s.behavior})",
             f"  verification:  {s.verification}{params}",
             f"  complement:    {s.complement or 'none'}",
             f"  queries:       {'random (the random-sampling baseline)' if s.query == 'random' else 'active'}",
             f"  labels:        {s.labels}: {_count(s.successes, 'success', 'successes')}, "
             f"{_count(s.failures, 'failure')}, on {_count(s.scans, 'scan')}",
             f"  classifier:    {_classifier_text(s)}{trained}",
             f"  margin:        {'not counted yet' if s.margin is None else f'{s.margin} candidates inside'}",
             f"  state:         {_state_text(s)}",
             f"  practice poses: {len(s.practice_poses) or 'none yet'}"]
    for p in s.practice_poses:
        x, y, yaw = p.pose
        lines.append(f"    {p.order:>2}  x {x:6.2f} m  y {y:6.2f} m  yaw {math.degrees(yaw):6.1f}°  "
                     f"{_count(p.visits, 'visit')}  {'finished: ' + p.finished if p.finished else 'not finished'}")
    return lines


def run_show(args: argparse.Namespace) -> int:
    from learning.report import overlay, overlay_scan, png_bytes, write_output

    if args.output.suffix.lower() != ".png":
        raise UserError(f"{args.output}: `rosco learn show` writes PNG: name the file OUT.png")
    with open_store(args.home) as store:
        check_action(store, args.action)
        scan = overlay_scan(store, args.action, args.scan)
        image = overlay(store, args.action, scan.id)
    write_output(args.output, png_bytes(image))
    print(f"wrote {args.output}: action '{args.action}', scan {scan.id}")
    return 0


def run_tune(args: argparse.Namespace) -> int:
    from learning.active import DEFAULT_COSTS, DEFAULT_GAMMAS
    from learning.report import tune_action

    with open_store(args.home) as store:
        check_action(store, args.action)
        tuning, record = tune_action(store, args.action, args.gammas or DEFAULT_GAMMAS, args.costs or DEFAULT_COSTS)
    print(f"tuned '{args.action}' on {record.trained_on_labels} labels (basis {record.basis_version}): "
          f"gamma {tuning.gamma:.3g}, C {tuning.cost:.3g}, balanced accuracy {tuning.score:.2f} (cross-validated)")
    print(f"recorded as classifier v{record.version}: the learner uses it from its next retrain")
    return 0


def run_export(args: argparse.Namespace) -> int:
    from learning.report import export

    with open_store(args.home) as store:
        check_action(store, args.action)
        written = export(store, args.action, args.output)
    for path in written:
        print(f"wrote {path}")
    return 0
