"""The learning experiment's report: README.md (the thesis' tables 9 and 10 for hand-made pairs,
11 and 12 for user-style ones, in its layout, with the baselines beside them), summary.json, CSV
files, plots and overlays, from the experiment's state and its learner store. Rewritten after
every step, so a partial run has a partial report."""
from __future__ import annotations

import csv
import io
import json
import statistics
from pathlib import Path
from typing import Any

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from experiments.learn import START_SPREAD_DEG, START_SPREAD_M, State, twin_name  # noqa: E402
from experiments.pairs import PAIRS  # noqa: E402
from learning.report import NoClassifierError, overlay  # noqa: E402
from learning.store import LearnerStore, LearnerStoreError  # noqa: E402
from rosco.files import write_file_atomically  # noqa: E402
from rosco.images import encode_rgb  # noqa: E402

OVERLAY_WIDTH = 640
# authored: (examples table, trials table, what, the thesis' median examples)
GROUPS = {"hand": (9, 10, "hand-made pairs", "77"), "user": (11, 12, "user-style pairs", "98.5")}


def arm_figures(trials: list[dict[str, Any]]) -> dict[str, Any]:
    """first_try, within_2 and success as fractions of the trials run, and the tries' counts.
    A trial not run (the device could not be reset, or the robot not driven to its start pose)
    counts for no arm: it is listed in not_run."""
    run = [t for t in trials if not str(t.get("note", "")).startswith("not run")]
    n = len(run)
    not_run = len(trials) - n
    if not n:
        return {"trials": 0, "not_run": not_run}
    ok = [t for t in run if t["success"]]
    # A success took a try even if the learner's verdict of it failed and it added no label.
    tries = [max(1, t["tries"]) for t in ok]
    return {"trials": n, "first_try": round(sum(k == 1 for k in tries) / n, 3),
            "within_2": round(sum(k <= 2 for k in tries) / n, 3), "success": round(len(ok) / n, 3),
            "tries_until_success": tries, "failures": n - len(ok), "not_run": not_run}


def summarize(state: State) -> dict[str, Any]:
    settings = state.settings
    actions: dict[str, Any] = {}
    for name in settings["pairs"]:
        for act in PAIRS[name].acts:
            trained = state.steps.get(f"train:{act.action}", {})
            twin = state.steps.get(f"train:{twin_name(act.action)}", {})
            by_arm = {arm: arm_figures([t for t in state.trials if t["action"] == act.action and t["arm"] == arm])
                      for arm in settings["arms"]}
            actions[act.action] = {
                "pair": name, "authored": PAIRS[name].authored, "label": act.label, "deployment": act.deployment,
                "examples": trained.get("labels_at_stop"), "positives": trained.get("positives"),
                "negatives": trained.get("negatives"), "converged": trained.get("converged"),
                "stop_reason": trained.get("stop_reason"), "wall_s_training": trained.get("wall_s"),
                **{k: by_arm["learned"].get(k) for k in ("trials", "first_try", "within_2", "success")},
                "baselines": {
                    "no_learning": {k: by_arm.get("no_learning", {}).get(k) for k in ("trials", "first_try", "success")},
                    "random": {"examples": twin.get("labels_at_stop"), "positives": twin.get("positives"),
                               "negatives": twin.get("negatives"),
                               **{k: by_arm.get("random", {}).get(k)
                                  for k in ("trials", "first_try", "within_2", "success")}},
                },
                "arms": by_arm,
            }
    walls = {}
    for name in settings["pairs"]:
        acts = [act.action for act in PAIRS[name].acts]
        steps = [state.steps.get(f"train:{a}", {}).get("wall_s") or 0.0 for a in acts]
        twins = [state.steps.get(f"train:{twin_name(a)}", {}).get("wall_s") or 0.0 for a in acts]
        trials = [t.get("wall_s", 0.0) for t in state.trials if t["action"] in acts]
        walls[name] = {"training_s": round(sum(steps), 1), "random_twins_s": round(sum(twins), 1),
                       "trials_s": round(sum(trials), 1)}
    return {"experiment": "learn", "seed": settings["seed"], "trials_per_action": settings["trials"],
            "label_budget": settings["budget"], "pairs": settings["pairs"],
            **_overall(actions, state.trials),
            "by_authoring": {group: _overall({a: v for a, v in actions.items() if v["authored"] == group},
                                             [t for t in state.trials if actions[t["action"]]["authored"] == group])
                             for group in ("hand", "user")},
            "wall_time": walls, "actions": actions}


def _overall(actions: dict[str, Any], trials: list[dict[str, Any]]) -> dict[str, Any]:
    """The headline figures over some actions and their trials."""
    examples = [a["examples"] for a in actions.values() if a["examples"] is not None]
    converged = [a["examples"] for a in actions.values() if a["converged"]]
    overall = arm_figures([t for t in trials if t["arm"] == "learned"])
    return {"median_examples": statistics.median(examples) if examples else None,
            "median_examples_to_converge": statistics.median(converged) if converged else None,
            "first_try_success": overall.get("first_try"), "within_2_tries": overall.get("within_2"),
            "baseline_first_try_success": arm_figures([t for t in trials if t["arm"] == "no_learning"])
            .get("first_try"),
            "random_first_try_success": arm_figures([t for t in trials if t["arm"] == "random"]).get("first_try")}


def write_report(state: State, out: Path, store_root: Path) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(state)
    write_file_atomically(out / "summary.json", (json.dumps(summary, indent=1) + "\n").encode())
    _write_csv(out / "trials.csv", state.trials,
               ["pair", "action", "arm", "trial", "start", "start_true", "tries", "success", "verdicts", "wall_s",
                "note", "run"])
    trained = [{"action": key.split(":", 1)[1], **value} for key, value in state.steps.items()
               if key.startswith("train:")]
    _write_csv(out / "training.csv", trained, ["action", "labels_at_stop", "positives", "negatives", "converged",
                                               "stop_reason", "budget", "wall_s"])
    labels = _labels(store_root, summary)
    _write_csv(out / "labels.csv", labels, ["action", "n", "label", "source", "stamp", "x", "y", "z"])
    _plots(out, summary, labels, store_root)
    write_file_atomically(out / "README.md", _readme(state, summary).encode())
    return summary


def _write_csv(path: Path, rows: list[dict[str, Any]], columns: list[str]) -> None:
    text = io.StringIO()
    writer = csv.DictWriter(text, columns, extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: json.dumps(v) if isinstance(v, (list, dict)) else v for k, v in row.items()})
    write_file_atomically(path, text.getvalue().encode())


def _labels(store_root: Path, summary: dict[str, Any]) -> list[dict[str, Any]]:
    if not (store_root / "default").exists():
        return []
    rows = []
    with LearnerStore("default", root=store_root) as store:
        known = {a.name for a in store.actions()}
        for action in summary["actions"]:
            for name in (action, twin_name(action)):
                if name in known:
                    rows += [{"action": name, "n": l.n, "label": l.label, "source": l.source, "stamp": l.stamp,
                              "x": round(l.point[0], 4), "y": round(l.point[1], 4), "z": round(l.point[2], 4)}
                             for l in store.labels(name)]
    return rows


def _plots(out: Path, summary: dict[str, Any], labels: list[dict[str, Any]], store_root: Path) -> None:
    actions = list(summary["actions"])
    if not labels:
        return
    # Learning curves: successes among the labels so far, active and random.
    fig, ax = plt.subplots(figsize=(7, 4))
    for action in actions:
        for name, style in ((action, "-"), (twin_name(action), ":")):
            series = [row["label"] for row in labels if row["action"] == name]
            if series:
                cumulative = [sum(v == 1 for v in series[:k + 1]) for k in range(len(series))]
                ax.plot(range(1, len(series) + 1), cumulative, style, label=name)
    ax.set_xlabel("labels")
    ax.set_ylabel("successes so far")
    ax.set_title("Learning curves (solid: active learning, dotted: random sampling)")
    ax.legend(fontsize=7)
    _save(fig, out / "learning_curves.png")
    # Examples per action.
    fig, ax = plt.subplots(figsize=(7, 4))
    xs = range(len(actions))
    for offset, key, name in ((-0.2, None, "active"), (0.2, "random", "random")):
        figures = [summary["actions"][a] if key is None else summary["actions"][a]["baselines"]["random"]
                   for a in actions]
        positives = [f.get("positives") or 0 for f in figures]
        negatives = [f.get("negatives") or 0 for f in figures]
        ax.bar([x + offset for x in xs], positives, 0.38, label=f"{name}: successes")
        ax.bar([x + offset for x in xs], negatives, 0.38, bottom=positives, label=f"{name}: failures", alpha=0.6)
    ax.set_xticks(list(xs), actions, rotation=20, fontsize=7)
    ax.set_ylabel("examples")
    ax.set_title("Examples per action")
    ax.legend(fontsize=7)
    _save(fig, out / "examples.png")
    # Tries until success, per arm.
    fig, ax = plt.subplots(figsize=(7, 4))
    arms = [arm for arm in ("learned", "random", "no_learning")
            if any(arm in a["arms"] for a in summary["actions"].values())]
    bins = ["1", "2", "3", "4+", "failed"]
    for k, arm in enumerate(arms):
        counts = [0] * len(bins)
        for figures in summary["actions"].values():
            found = figures["arms"].get(arm, {})
            for tries in found.get("tries_until_success", []):
                counts[min(tries, 4) - 1] += 1
            counts[-1] += found.get("failures", 0)
        ax.bar([x + (k - 1) * 0.27 for x in range(len(bins))], counts, 0.27, label=arm.replace("_", " "))
    ax.set_xticks(range(len(bins)), bins)
    ax.set_xlabel("tries until success")
    ax.set_ylabel("trials")
    ax.set_title("Tries until success (all actions)")
    ax.legend(fontsize=7)
    _save(fig, out / "tries.png")
    # Overlays: the predicted success region over each action's latest scan.
    with LearnerStore("default", root=store_root) as store:
        for action in actions:
            for name in (action, twin_name(action)):
                try:
                    image = overlay(store, name)
                except (NoClassifierError, LearnerStoreError):
                    continue
                height, width = image.shape[:2]
                small = cv2.resize(image, (OVERLAY_WIDTH, round(height * OVERLAY_WIDTH / width)),
                                   interpolation=cv2.INTER_AREA)
                write_file_atomically(out / "overlays" / f"{name}.jpg", encode_rgb(small, 85))


def _save(fig: Any, path: Path) -> None:
    data = io.BytesIO()
    fig.tight_layout()
    fig.savefig(data, format="png", dpi=110)
    plt.close(fig)
    write_file_atomically(path, data.getvalue())


def _fraction(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.0f} %"


def _readme(state: State, summary: dict[str, Any]) -> str:
    s = state.settings
    lines = [
        "# Learning where behaviors succeed: thesis tables 9 to 12 in simulation",
        "",
        f"Made by `rosco experiment learn --pairs {','.join(s['pairs'])} --trials {s['trials']} --budget {s['budget']} "
        f"--seed {s['seed']} --seed-error {s.get('seed_error_cm', 0.0):g} --rtf {s.get('rtf', 'max')}"
        f"{'' if s.get('random_baseline', True) else ' --no-random-baseline'}` (seed "
        f"{s['seed']}; the same command goes on after an interruption). The simulator ran "
        "with its default camera errors and base odometry noise; success is the simulator's ground truth. See "
        "docs/learning.md for what each step does.",
        "",
        f"The user's rough point of each action, in cm in the task frame (drawn with σ "
        f"{s.get('seed_error_cm', 0.0):g} cm on the surface): "
        + ", ".join(f"{key.split(':', 1)[1]} ({', '.join(f'{v:g}' for v in step.get('seed_point_cm', [0, 0, 0]))})"
                    for key, step in state.steps.items()
                    if key.startswith("init:") and step.get("query") == "active") + ".",
        "",
        *_progress(state, summary),
    ]
    for group, (examples_table, trials_table, title, thesis_median) in GROUPS.items():
        actions = {action: a for action, a in summary["actions"].items() if a["authored"] == group}
        if actions:
            lines += _tables(actions, summary["by_authoring"][group], s["trials"], examples_table, trials_table,
                             title, thesis_median)
            lines += _failures([t for t in state.trials if t["action"] in actions])
    lines += ["", "## Overall", "",
              "| figure | learned | random sampling | no learning | target [thesis] |", "|---|---|---|---|---|",
              f"| first-try success | {_fraction(summary['first_try_success'])} | "
              f"{_fraction(summary['random_first_try_success'])} | {_fraction(summary['baseline_first_try_success'])} "
              f"| ≥ 95 % [88.3 %] |",
              f"| success within 2 tries | {_fraction(summary['within_2_tries'])} | | | 100 % [97.5 %] |",
              f"| median examples to converge | {_num(summary['median_examples_to_converge'])} | | | "
              "≤ 60 [77 hand-made, 98.5 user-made] |", "",
              "Wall time per pair, on 2 cores: "
              + "; ".join(f"{name}: training {w['training_s'] / 60:.1f} min, random twins {w['random_twins_s'] / 60:.1f} "
                          f"min, trials {w['trials_s'] / 60:.1f} min" for name, w in summary["wall_time"].items())
              + " (target: ≤ 20 min per pair's training).", "",
              "Files: summary.json, trials.csv (every trial), training.csv, labels.csv (every label), "
              "learning_curves.png, examples.png, tries.png, overlays/ (the predicted success region).", ""]
    return "\n".join(lines)


def _tables(actions: dict[str, Any], figures: dict[str, Any], trials: int, examples_table: int, trials_table: int,
            title: str, thesis_median: str) -> list[str]:
    lines = [f"## Table {examples_table}: training examples gathered for each action ({title})", "",
             "| Action | Positive Ex. | Negative Ex. | Total | stopped because | random sampling: Pos. / Neg. |",
             "|---|---|---|---|---|---|"]
    for action, a in actions.items():
        r = a["baselines"]["random"]
        lines.append(f"| {a['label']} (`{action}`) | {_num(a['positives'])} | {_num(a['negatives'])} | "
                     f"{_num(a['examples'])} | {a['stop_reason'] or '-'} | "
                     f"{_num(r['positives'])} / {_num(r['negatives'])} |")
    lines += ["", f"Median examples per action: {_num(figures['median_examples'])}; of the actions whose stop rule "
              f"fired: {_num(figures['median_examples_to_converge'])} (thesis: {thesis_median}).", "",
              f"## Table {trials_table}: tries until success in {trials} trials per action ({title})",
              "", "Each trial starts from its own start pose, drawn around the deployment's parking pose "
              f"(±{START_SPREAD_M * 100:g} cm, ±{START_SPREAD_DEG:g}°); the three arms of a trial start from the "
              "same pose.", "",
              "| Action | 1st try | 2nd try | 3rd+ | failed | first try: random sampling | first try: no learning |",
              "|---|---|---|---|---|---|---|"]
    for a in actions.values():
        learned = a["arms"]["learned"]
        if not learned.get("trials"):
            continue
        tries = learned["tries_until_success"]
        lines.append(f"| {a['label']} | {tries.count(1)} | {tries.count(2)} | {sum(t >= 3 for t in tries)} | "
                     f"{learned['failures']} | {_fraction(a['baselines']['random'].get('first_try'))} | "
                     f"{_fraction(a['baselines']['no_learning'].get('first_try'))} |")
    lines += ["", f"First try {_fraction(figures['first_try_success'])}, within 2 tries "
              f"{_fraction(figures['within_2_tries'])} (no learning: first try "
              f"{_fraction(figures['baseline_first_try_success'])}).", ""]
    return lines


def _failures(trials: list[dict[str, Any]]) -> list[str]:
    """What happened in each trial that did not succeed: a try that failed, a run that aborted
    before it tried (which counts as failed), or a trial not run."""
    failed = [t for t in trials if not t["success"]]
    if not failed:
        return []
    return ["Trials that did not succeed:", ""] + [
        f"- `{t['action']}`, {t['arm'].replace('_', ' ')}, trial {t['trial']}: "
        f"{t.get('note') or t.get('run') or 'failed'}" for t in failed] + [""]


def _progress(state: State, summary: dict[str, Any]) -> list[str]:
    """A line saying the run is not finished, if it is not."""
    s = state.settings
    arms = [a for a in s["arms"] if a != "random" or s.get("random_baseline", True)]
    twins = 2 if s.get("random_baseline", True) else 1
    steps = sum(key.startswith("train:") for key in state.steps)
    trials = len(state.trials)
    want_steps, want_trials = twins * len(summary["actions"]), len(summary["actions"]) * s["trials"] * len(arms)
    if steps >= want_steps and trials >= want_trials:
        return []
    return [f"**Under way:** {steps} of {want_steps} training steps and {trials} of {want_trials} trials done; "
            "the same command goes on from here.", ""]


def _num(value: Any) -> str:
    return "-" if value is None else str(value)
